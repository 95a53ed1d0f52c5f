// A static file server for the browser tests and the bench: serves directories under URL prefixes, on 127.0.0.1
// and a free port, with HTTP Range requests (progressive loading) and no caching.
import { createServer } from 'node:http';
import { open, stat } from 'node:fs/promises';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { gzipSync } from 'node:zlib';

const TYPES = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json',
  '.wasm': 'application/wasm', '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream',
  '.png': 'image/png', '.jpg': 'image/jpeg', '.jpeg': 'image/jpeg', '.css': 'text/css', '.ktx2': 'image/ktx2',
};

/**
 * mounts: { '/': rootDir, '/out/': otherDir }. options.port: the port (default: a free one). options.gzip: answer whole-file requests that accept it with
 * Content-Encoding: gzip (level 9, compressed once per file and kept), as a web server serving glTF would.
 * Resolves with { url, close() } once listening.
 */
export function startServer(mounts, options = {}) {
  const gzipped = new Map();
  const prefixes = Object.keys(mounts).sort((a, b) => b.length - a.length);
  const server = createServer(async (req, res) => {
    try {
      const requestUrl = new URL(req.url, 'http://x');
      const path = decodeURIComponent(requestUrl.pathname);
      const prefix = prefixes.find((p) => path.startsWith(p));
      const dir = prefix && normalize(resolve(mounts[prefix]) + sep);
      const file = prefix && normalize(join(dir, path.slice(prefix.length)));
      if (!file || !file.startsWith(dir)) {  // nothing outside the mounted directories
        res.writeHead(403).end();
        return;
      }
      const info = await stat(file).catch(() => null);
      if (!info?.isFile()) {
        res.writeHead(404).end('not found');
        return;
      }
      let begin = 0, end = info.size - 1, status = 200;
      // ?norange: answer as a server without Range support would (the whole file, HTTP 200).
      const range = requestUrl.searchParams.has('norange') ? null : /^bytes=(\d*)-(\d*)$/.exec(req.headers.range ?? '');
      if (range) {
        begin = range[1] ? Number(range[1]) : Math.max(0, info.size - Number(range[2]));
        end = range[1] && range[2] ? Math.min(Number(range[2]), info.size - 1) : info.size - 1;
        if (begin > end || begin >= info.size) {
          res.writeHead(416, { 'Content-Range': `bytes */${info.size}` }).end();
          return;
        }
        status = 206;
      }
      const headers = {
        'Content-Type': TYPES[extname(file).toLowerCase()] ?? 'application/octet-stream',
        'Content-Length': end - begin + 1, 'Accept-Ranges': 'bytes', 'Cache-Control': 'no-store',
      };
      if (status === 206) headers['Content-Range'] = `bytes ${begin}-${end}/${info.size}`;
      const handle = await open(file);
      let body = Buffer.alloc(end - begin + 1);
      await handle.read(body, 0, body.length, begin);
      await handle.close();
      if (options.gzip && status === 200 && /\bgzip\b/.test(req.headers['accept-encoding'] ?? '')) {
        const key = `${file}:${info.mtimeMs}`;
        if (!gzipped.has(key)) gzipped.set(key, gzipSync(body, { level: 9 }));
        body = gzipped.get(key);
        headers['Content-Encoding'] = 'gzip';
        headers['Content-Length'] = body.length;
      }
      res.writeHead(status, headers).end(req.method === 'HEAD' ? undefined : body);
    } catch (e) {
      res.writeHead(500).end(String(e));
    }
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(options.port ?? 0, '127.0.0.1', () => resolve({
      url: `http://127.0.0.1:${server.address().port}`,
      close: () => new Promise((r) => { server.closeAllConnections?.(); server.close(() => r()); }),
    }));
  });
}

// Standalone: node server.mjs [DIR] [PORT]: serves DIR (default .) on 127.0.0.1:PORT (default 8080), e.g. the
// repository for the viewer (src/web/viewer/index.html); Range requests give the viewer its progressive loads.
if (import.meta.url === `file://${process.argv[1]}`) {
  const dir = process.argv[2] ?? '.';
  const s = await startServer({ '/': dir }, { port: Number(process.argv[3] ?? 8080) });
  console.log(`serving ${dir} at ${s.url}/`);
}
