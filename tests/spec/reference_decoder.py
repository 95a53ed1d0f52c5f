#!/usr/bin/env python3
"""Independent TDCT decoder written from extension_spec/EXT_tdct_compression/README.md alone (slow, for tests).

It shares no code with src/decoder: check_spec.py decodes the frozen golden stream with it and compares bit for bit."""
import math, struct

def f32(x): return struct.unpack('<f', struct.pack('<f', x))[0]

class Reject(Exception): pass

QMAX = (1 << 30) - 1

class RC:
    def __init__(self, data):
        self.d = data; self.pos = 0; self.over = 0; self.code = 0; self.range = 0xFFFFFFFF
        for _ in range(5): self.code = ((self.code << 8) | self.nb()) & 0xFFFFFFFF
    def nb(self):
        if self.pos < len(self.d):
            self.pos += 1; return self.d[self.pos - 1]
        self.over += 1; return 0
    def norm(self):
        while self.range < (1 << 24):
            self.range = (self.range << 8) & 0xFFFFFFFF
            self.code = ((self.code << 8) | self.nb()) & 0xFFFFFFFF
    def bit(self, m, k):
        bound = (self.range >> 12) * m[k]
        if self.code < bound: self.range = bound; b = 0
        else: self.code -= bound; self.range -= bound; b = 1
        p = m[k]; m[k] = p - (p >> 5) if b else p + ((4096 - p) >> 5)
        self.norm(); return b
    def direct(self, n):
        v = 0
        for _ in range(n):
            self.range >>= 1
            b = 1 if self.code >= self.range else 0
            if b: self.code -= self.range
            v = (v << 1) | b; self.norm()
        return v

def uint_model(): return [2048] * 31
def uint(rc, M):
    length = 0
    while length < 30:
        if rc.bit(M, length) == 0: break
        length += 1
    return ((1 << length) + rc.direct(length)) - 1
def sint_model(): return {'z': [2048], 's': [2048], 'm': uint_model()}
def sint(rc, S):
    if rc.bit(S['z'], 0) == 0: return 0
    neg = rc.bit(S['s'], 0); m = uint(rc, S['m'])
    if m >= QMAX: raise Reject('sint')
    return -(m + 1) if neg else m + 1

def parse(s):
    u16 = lambda o: struct.unpack_from('<H', s, o)[0]; u32 = lambda o: struct.unpack_from('<I', s, o)[0]
    f = lambda o: struct.unpack_from('<f', s, o)[0]
    assert s[:4] == b'TDCT' and s[4] in (1, 2) and s[6] == 0 and s[7] & ~0x02 == 0   # kFlagLevelOrder changes no decoding
    h = dict(major=s[4], minor=s[5], V=u32(8), F=u32(12), N=u16(16), K=u16(18), A=s[20], ap=s[21], C=s[22], L=s[23],
             center=[f(24), f(28), f(32)], scale=f(36))
    o = 40; h['R'] = 1; h['first_vertex'] = [0]
    if h['major'] == 2:                      # range table, range starts
        h['R'] = u16(40); o = 44
        if not 1 <= h['R'] <= 64 or u16(42) != 0: raise Reject('range table')
        for _ in range(h['R'] - 1):
            h['first_vertex'].append(u32(o)); o += 4
            if not h['first_vertex'][-2] < h['first_vertex'][-1] < h['V']: raise Reject('range start')
    h['ch'] = []
    for _ in range(h['C']):
        h['ch'].append(dict(type=s[o], pred=s[o+1], cpred=s[o+2], transform=s[o+3], step=f(o+4)))
        if s[o+3] > 1 or (s[o+3] == 1 and not (h['major'] == 2 and h['minor'] >= 1 and h['N'] <= 256)):
            raise Reject('transform')
        o += 8
    h['ly'] = []
    for _ in range(h['L']):
        if h['major'] == 2:                  # layer record, then R substream records
            if u16(o+2) != 0: raise Reject('entropy_coder')
            subs = [(u32(o+4+8*r), u32(o+8+8*r)) for r in range(h['R'])]
            h['ly'].append(dict(first=u16(o), subs=subs)); o += 4 + 8*h['R']
        else:
            h['ly'].append(dict(first=u16(o), subs=[(u32(o+4), u32(o+8))])); o += 12
    h['payload'] = o
    return h

def cospi(m, n):
    c = {k: 1.0 / float(math.factorial(k)) for k in range(2, 20)}
    rr = m % (4*n); q = rr // n; w = rr - q*n
    use_sin = q % 2 == 1; neg = q in (1, 2)
    if 2*w > n: w = n - w; use_sin = not use_sin
    x = float(w) * (math.pi / (2.0*float(n))); x2 = x*x
    if use_sin:
        r = c[19]
        for k, sg in ((17,-1),(15,1),(13,-1),(11,1),(9,-1),(7,1),(5,-1),(3,1)): r = r*x2 - c[k] if sg < 0 else r*x2 + c[k]
        v = x - (r*x2)*x
    else:
        r = c[18]
        for k, sg in ((16,-1),(14,1),(12,-1),(10,1),(8,-1),(6,1),(4,-1),(2,1)): r = r*x2 - c[k] if sg < 0 else r*x2 + c[k]
        v = 1.0 - r*x2
    return -v if neg else v

def models(C):
    """A fresh set of context models (all probabilities 2048)."""
    return dict(same=[2048], tree=[2048] * 2048, aff=[sint_model() for _ in range(3)],
                eob=[[uint_model() for _ in range(8)] for _ in range(C)],
                sig=[[[2048]*9 for _ in range(8)] for _ in range(C)], sgn=[[2048]*8 for _ in range(C)],
                g1=[[[2048]*9 for _ in range(8)] for _ in range(C)], g2=[[[2048]*9 for _ in range(8)] for _ in range(C)],
                rem=[[uint_model() for _ in range(8)] for _ in range(C)],
                bm=uint_model(), be=uint_model(), bv=sint_model())

def decode(s, bases, J=None, inspect=None):
    """Decodes the first J layers (all by default): (header, frames per channel). With a dict `inspect`, only the
    entropy-coded values are decoded and put in it (labels, quantised maps, end-of-block counts, coefficient rows),
    and frames is None: for analyses of what a stream codes (tests/bench/rd_prototypes.py)."""
    import binascii
    h = parse(s); V, F, N, K, C, L, R = h['V'], h['F'], h['N'], h['K'], h['C'], h['L'], h['R']
    T = F - 1; B = (T + N - 1) // N if T else 0
    nb = [min(N, T - b*N) for b in range(B)]
    end = [h['ly'][j+1]['first'] if j + 1 < L else N for j in range(L)]
    label = [0]*V; q = {}; eob = {}; Q = {}; cb = {}
    for ch in range(C):
        for b in range(B): eob[ch, b] = [0]*(3*V)
    mclass = lambda n: min(7, n.bit_length())
    small = lambda x: 2 if abs(x) >= 2 else (1 if x else 0)

    def labels(rc, M, v0, v1):
        bits = 0
        while (1 << bits) < K: bits += 1
        for v in range(v0, v1):
            if v > v0 and rc.bit(M['same'], 0) == 1: label[v] = label[v-1]; continue
            node = 1; lab = 0
            for _ in range(bits):
                bt = rc.bit(M['tree'], node); lab = 2*lab + bt; node = 2*node + bt
            if lab >= K: raise Reject('label')
            label[v] = lab

    def affine_maps(rc, M, k0, k1):
        qI = [0]*12; qI[0] = qI[5] = qI[10] = 1 << h['A']
        for k in range(k0, k1):
            for g in range(T):
                for jj in range(12):
                    p1 = q[k, g-1][jj] if g >= 1 else qI[jj]; p2 = q[k, g-2][jj] if g >= 2 else qI[jj]
                    pred = qI[jj] if h['ap'] == 0 else p1 if h['ap'] == 1 else 2*p1 - p2
                    cls = 2 if jj % 4 == 3 else (0 if jj // 4 == jj % 4 else 1)
                    q.setdefault((k, g), [0]*12)[jj] = pred + sint(rc, M['aff'][cls])
                    if abs(q[k, g][jj]) > QMAX: raise Reject('aff')

    def end_of_block(rc, M, v0, v1):
        for ch in range(C):
            for b in range(B):
                e = eob[ch, b]
                for i in range(3*v0, 3*v1):
                    ctx = mclass(e[i-3]) if i >= 3*v0 + 3 else 0
                    e[i] = uint(rc, M['eob'][ch][ctx])
                    if e[i] > nb[b]: raise Reject('eob')

    def coded_bases(rc, M):                  # 2.1: after range 0's end-of-block counts
        for ch in range(C):
            if h['ch'][ch]['transform'] != 1: continue
            for b in range(B):
                n = nb[b]; m = uint(rc, M['bm'])
                if m > min(n, 3*V): raise Reject('basis components')
                cols = []
                for _ in range(m):
                    e = uint(rc, M['be'])
                    if e > 30: raise Reject('basis exponent')
                    sc = 1.0
                    for _ in range(e): sc = f32(sc * 0.5)
                    col = []; prev = 0
                    for _ in range(n):
                        prev += sint(rc, M['bv'])
                        if abs(prev) > (1 << 24) - 1: raise Reject('basis value')
                        col.append(f32(f32(float(prev)) * sc))
                    cols.append(col)
                cb[ch, b] = cols                 # cols[k][l]: component k at frame l

    def bands(rc, M, j, v0, v1):
        for band in range(h['ly'][j]['first'], end[j]):
            bc = 0 if band == 0 else min(7, 1 + band.bit_length() - 1)
            for ch in range(C):
                for b in range(B):
                    if band >= nb[b]: continue
                    row = Q.setdefault((ch, b, band), [0.0]*(3*V)); prev = Q.get((ch, b, band-1)); e = eob[ch, b]
                    cp = h['ch'][ch]['cpred'] == 1
                    for i in range(3*v0, 3*v1):
                        first = i < 3*v0 + 3                       # no previous vertex in the range
                        pd = row[i-3] if cp and not first else 0.0
                        if e[i] <= band: row[i] = pd; continue
                        ctx = (3*small(prev[i]) if band > 0 else 0) + (small(row[i-3]) if not first else 0)
                        nz = 1 if band + 1 == e[i] else rc.bit(M['sig'][ch][bc], ctx)
                        if not nz: row[i] = pd; continue
                        neg = rc.bit(M['sgn'][ch], bc); m = 1
                        if rc.bit(M['g1'][ch][bc], ctx):
                            m = 2
                            if rc.bit(M['g2'][ch][bc], ctx):
                                r = uint(rc, M['rem'][ch][bc])
                                if r > QMAX - 3: raise Reject('rem')
                                m = 3 + r
                        row[i] = f32(f32(float(-m if neg else m)) + pd)

    off = h['payload']; J = J or L
    shared = models(C)                       # 1.0: one set of models for the whole decode
    for j in range(J):
        for r in range(R):
            size, crc = h['ly'][j]['subs'][r]
            data = s[off:off + size]; off += size
            if binascii.crc32(data) != crc: raise Reject('crc')
            rc = RC(data)
            if h['major'] == 1:
                M = shared
                if j == 0: labels(rc, M, 0, V); affine_maps(rc, M, 0, K); end_of_block(rc, M, 0, V)
                bands(rc, M, j, 0, V)
            else:                            # 2.0: fresh models per (layer, range) substream
                M = models(C)
                v0 = h['first_vertex'][r]; v1 = h['first_vertex'][r+1] if r + 1 < R else V
                if j == 0:
                    affine_maps(rc, M, r*K // R, (r+1)*K // R); labels(rc, M, v0, v1); end_of_block(rc, M, v0, v1)
                    if r == 0: coded_bases(rc, M)
                bands(rc, M, j, v0, v1)
            if rc.over: raise Reject('overrun')
    if inspect is not None:
        inspect.update(labels=label, maps=q, eob=eob, rows=Q, bases=cb)
        return h, None
    D = end[J-1]
    step = 1.0
    for _ in range(h['A']): step = f32(step * 0.5)
    ts = f32(h['scale'] * step); cen = h['center']
    maps = {}
    for (k, g), qq in q.items():
        Lm = [[f32(f32(float(qq[4*r+c])) * step) for c in range(3)] for r in range(3)]
        of = [f32(cen[r] + f32(f32(float(qq[4*r+3])) * ts)) for r in range(3)]
        maps[k, g] = (Lm, of)
    out = []
    for ch in range(C):
        x0 = bases[ch]; frames = [list(x0)]
        st = h['ch'][ch]['step']; pr = h['ch'][ch]['pred']
        for b in range(B):
            n = nb[b]; e = eob[ch, b]; bands = min(D, max(e))
            X = [[f32(v * st) for v in Q[ch, b, c]] for c in range(bands)]
            a0 = math.sqrt(1.0/n); a = math.sqrt(2.0/n)
            if h['ch'][ch]['transform'] == 1:    # coded basis: zero past its components
                cols = cb[ch, b]
                basis = [[cols[c][l] if c < len(cols) else 0.0 for c in range(bands)] for l in range(n)]
            else:
                basis = [[f32((a0 if c == 0 else a) * cospi((2*l+1)*c, n)) for c in range(bands)] for l in range(n)]
            for l in range(n):
                f = 1 + b*N + l; fr = []
                for v in range(V):
                    Lm, of = maps[label[v], f-1]; x = x0[3*v:3*v+3]
                    if pr == 0:
                        d = [f32(x[r] - cen[r]) for r in range(3)]
                        p = [f32(f32(f32(f32(Lm[r][0]*d[0]) + f32(Lm[r][1]*d[1])) + f32(Lm[r][2]*d[2])) + of[r]) for r in range(3)]
                    elif pr == 1:
                        p = [f32(f32(f32(Lm[r][0]*x[0]) + f32(Lm[r][1]*x[1])) + f32(Lm[r][2]*x[2])) for r in range(3)]
                    else: p = list(x)
                    for aa in range(3):
                        acc = 0.0
                        for c in range(bands): acc = f32(acc + f32(basis[l][c] * X[c][3*v+aa]))
                        fr.append(f32(p[aa] + acc))
                frames.append(fr)
        out.append(frames)
    return h, out


# ---- Keyed-track stream (stream_type 1), from the spec's "Appendix: Keyed-track stream" ------------------------

class TrackReject(Reject):
    """A rejected track stream; `code` is the result the spec gives (TRUNCATED, CORRUPT, UNSUPPORTED, LIMITS)."""
    def __init__(self, code, why):
        Reject.__init__(self, '%s: %s' % (code, why)); self.code = code

def f32_bits(x): return struct.unpack('<I', struct.pack('<f', x))[0]
def bits_f32(b): return struct.unpack('<f', struct.pack('<I', b))[0]
def okey(b): return (~b & 0xFFFFFFFF) if b & 0x80000000 else b | 0x80000000
def from_okey(k): return k ^ 0x80000000 if k & 0x80000000 else ~k & 0xFFFFFFFF
def finite(x): return not (math.isinf(x) or math.isnan(x))

def step_of_code(s):
    e = s // 4; m = s - 4 * e                               # floor division: s = 4 e + m, 0 <= m <= 3
    return math.ldexp(1.0 + 0.25 * m, e)                    # exact in binary32

def mclass(n): return min(7, n.bit_length())
def bclass(band): return 0 if band == 0 else min(7, band.bit_length())
def small(x): return 2 if abs(x) >= 2 else (1 if x else 0)

TRACK_LIMITS = dict(tracks=1 << 14, components=1024, keys=1 << 20, block=256, values=1 << 28,
                    min_step=-400, max_step=159)

def decode_tracks(s):
    """Returns (descriptors, [floats of track 0, floats of track 1, ...]) or raises TrackReject."""
    import binascii
    u32 = lambda o: struct.unpack_from('<I', s, o)[0]
    L = TRACK_LIMITS
    if len(s) < 8: raise TrackReject('TRUNCATED', 'header')
    if s[:4] != b'TDCT' or s[4] != 1 or s[6] != 1 or s[7] != 0: raise TrackReject('UNSUPPORTED', 'header')
    if len(s) < 24: raise TrackReject('TRUNCATED', 'header')
    T, P, crc = u32(8), u32(12), u32(16)
    if u32(20) != 0 or T == 0: raise TrackReject('CORRUPT', 'header')
    if T > L['tracks']: raise TrackReject('LIMITS', 'track_count')
    if 24 + P > len(s): raise TrackReject('TRUNCATED', 'payload')
    payload = s[24:24 + P]
    if binascii.crc32(payload) != crc: raise TrackReject('CORRUPT', 'crc')
    rc = RC(payload)
    bit = lambda: [2048]
    M = {name: bit() for name in ('is_times', 'is_quaternion', 'cubic', 'dct', 'times_not_uniform', 'times_raw',
                                  'same_components', 'same_keys', 'same_block', 'same_uniform_times')}
    U = {name: uint_model() for name in ('components', 'keys', 'block', 'first_delta')}
    S = {name: sint_model() for name in ('step_change', 'uniform_residual', 'delta_step')}
    coef = [dict(dc=sint_model(), ac_count=[uint_model() for _ in range(8)],
                 significant=[[2048] * 3 for _ in range(8)], sign=[2048] * 8,
                 greater_than_1=[[2048] * 3 for _ in range(8)], remainder=[uint_model() for _ in range(8)])
            for _ in range(2)]
    b = lambda name: rc.bit(M[name], 0)

    def corrupt(why): raise TrackReject('CORRUPT', why)
    def sint_or_corrupt(model):
        try: return sint(rc, model)
        except TrackReject: raise
        except Reject: corrupt('signed magnitude')

    # Descriptors.
    ctx = dict(components=0, keys=0, block=0, step=0)
    tracks = []; total = 0
    for i in range(T):
        t = dict(groups=1, components=1, block=0, step=0); bad = False
        if b('is_times'):
            t['kind'] = 0
            t['coding'] = 0 if not b('times_not_uniform') else (2 if b('times_raw') else 1)
        else:
            t['kind'] = 2 if b('is_quaternion') else 1
            t['groups'] = 3 if b('cubic') else 1
            if t['kind'] == 2: t['components'] = 4
            elif b('same_components'): t['components'] = ctx['components']
            else:
                c = uint(rc, U['components']); bad |= c >= L['components']; t['components'] = c + 1
            t['coding'] = 1 if b('dct') else 0
        if b('same_keys'): t['keys'] = ctx['keys']
        else:
            k = uint(rc, U['keys']); bad |= k >= L['keys']; t['keys'] = k + 1
        dct = t['kind'] != 0 and t['coding'] == 1
        if dct:
            if b('same_block'): t['block'] = ctx['block']
            else:
                n = uint(rc, U['block']); bad |= n >= L['block']; t['block'] = n + 1
            try: change = sint(rc, S['step_change'])
            except Reject: change = 0; bad = True
            code = ctx['step'] + change
            if not L['min_step'] <= code <= L['max_step']: bad = True; code = 0
            t['step'] = 0 if bad else code
            ctx['block'] = t['block']; ctx['step'] = t['step']
        bad |= t['keys'] == 0 or t['components'] == 0 or (dct and t['block'] == 0)
        if t['kind'] != 0: ctx['components'] = t['components']
        ctx['keys'] = t['keys']
        if rc.over: corrupt('descriptor overrun')
        if bad: corrupt('descriptor')
        total += t['keys'] * t['groups'] * t['components']
        if total > L['values']: raise TrackReject('LIMITS', 'values')
        tracks.append(t)

    # Data.
    uniform = None; out = []
    for t in tracks:
        K = t['keys']
        if t['kind'] == 0:
            v = [0.0] * K
            if t['coding'] == 0:
                if uniform is None or not b('same_uniform_times'):
                    uniform = (bits_f32(rc.direct(32)), bits_f32(rc.direct(32)))
                start, interval = uniform
                for k in range(K):
                    pred = f32(start + f32(float(k) * interval))
                    r = sint_or_corrupt(S['uniform_residual'])
                    if not finite(pred): corrupt('uniform prediction')
                    key = okey(f32_bits(pred)) + r
                    if not 0 <= key <= 0xFFFFFFFF: corrupt('uniform key')
                    v[k] = bits_f32(from_okey(key))
            elif t['coding'] == 1:
                key = rc.direct(32); v[0] = bits_f32(from_okey(key)); delta = 0
                for k in range(1, K):
                    if k == 1: delta = uint(rc, U['first_delta']) + 1
                    else: delta += sint_or_corrupt(S['delta_step'])
                    if delta < 1 or key + delta > 0xFFFFFFFF: corrupt('delta key')
                    key += delta; v[k] = bits_f32(from_okey(key))
            else:
                v = [bits_f32(rc.direct(32)) for _ in range(K)]
            for k in range(K):
                if not finite(v[k]) or (k > 0 and not v[k] > v[k - 1]): corrupt('times')
        else:
            W = t['groups'] * t['components']; v = [0.0] * (K * W)
            if t['coding'] == 0:
                for j in range(W):
                    x = bits_f32(rc.direct(32))
                    if not finite(x): corrupt('constant')
                    for k in range(K): v[k * W + j] = x
            else:
                m = coef[1 if t['kind'] == 2 else 0]; N = t['block']; step = step_of_code(t['step'])
                for j in range(W):                               # j = g * components + c
                    q = [0] * K; counts = []; prev_dc = 0; prev_count = 0
                    for start in range(0, K, N):
                        n = min(N, K - start)
                        dc = prev_dc + sint_or_corrupt(m['dc'])
                        if abs(dc) > QMAX: corrupt('dc')
                        q[start] = prev_dc = dc
                        cnt = uint(rc, m['ac_count'][mclass(prev_count)])
                        if cnt >= n: corrupt('ac count')
                        counts.append(cnt); prev_count = cnt
                        for band in range(1, cnt + 1):
                            bc = bclass(band); cx = small(q[start + band - 1]) if band > 1 else 0
                            nz = 1 if band == cnt else rc.bit(m['significant'][bc], cx)
                            if not nz: continue
                            neg = rc.bit(m['sign'], bc); mag = 1
                            if rc.bit(m['greater_than_1'][bc], cx):
                                rest = uint(rc, m['remainder'][bc])
                                if rest > QMAX - 2: corrupt('remainder')
                                mag = 2 + rest
                            q[start + band] = -mag if neg else mag
                    if rc.over: corrupt('overrun')
                    for bi, start in enumerate(range(0, K, N)):
                        n = min(N, K - start); a0 = math.sqrt(1.0 / n); a = math.sqrt(2.0 / n)
                        cnt = counts[bi]
                        X = [f32(f32(float(q[start + c])) * step) for c in range(cnt + 1)]
                        for l in range(n):
                            acc = 0.0
                            for c in range(cnt + 1):
                                w = f32((a0 if c == 0 else a) * cospi((2 * l + 1) * c, n))
                                acc = f32(acc + f32(w * X[c]))
                            v[(start + l) * W + j] = acc
                if t['kind'] == 2:
                    g = 1 if t['groups'] == 3 else 0
                    for k in range(K):
                        o = k * W + 4 * g; x = v[o:o + 4]
                        s2 = f32(f32(f32(f32(x[0] * x[0]) + f32(x[1] * x[1])) + f32(x[2] * x[2])) + f32(x[3] * x[3]))
                        if not (s2 > 0.0) or not (s2 < math.inf): v[o:o + 4] = [0.0, 0.0, 0.0, 1.0]
                        else:
                            r = f32(math.sqrt(s2)); v[o:o + 4] = [f32(y / r) for y in x]
                if not all(finite(x) for x in v): corrupt('values')
        if rc.over: corrupt('overrun')
        out.append(v)
    return tracks, out
