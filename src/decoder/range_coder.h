// Binary adaptive range coder (the LZMA construction): 12-bit probabilities, carry propagation through a
// cached byte. The encoder and the decoder share the probability model and its update rule, so that the two
// directions cannot drift apart.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tdct {

constexpr int kProbBits = 12;
constexpr uint32_t kProbOne = 1u << kProbBits;
constexpr int kAdaptShift = 5;
constexpr uint32_t kRangeTop = 1u << 24;

// Probability (scaled by 2^12) that the next bit is 0.
struct BitModel {
  uint16_t p = kProbOne / 2;
  void update(int bit) {
    if (bit)
      p = uint16_t(p - (p >> kAdaptShift));
    else
      p = uint16_t(p + ((kProbOne - p) >> kAdaptShift));
  }
};

class RangeEncoder {
 public:
  explicit RangeEncoder(std::vector<uint8_t>* out) : out_(out) {}
  // Continues into another vector (a copy of this encoder's output so far): the encoder resumes from a saved
  // state, e.g. a stream prefix that several encodings share.
  void rebind(std::vector<uint8_t>* out) { out_ = out; }

  void bit(BitModel& m, int b) {
    uint32_t bound = (range_ >> kProbBits) * m.p;
    if (!b) {
      range_ = bound;
    } else {
      low_ += bound;
      range_ -= bound;
    }
    m.update(b);
    normalize();
  }
  // Equiprobable bits, most significant first.
  void direct(uint32_t value, int count) {
    for (int i = count - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1) low_ += range_;
      normalize();
    }
  }
  void finish() {
    for (int i = 0; i < 5; ++i) shift_low();
  }

 private:
  void normalize() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  void shift_low() {
    if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      uint8_t carry = uint8_t(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_->push_back(uint8_t(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = uint8_t(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  std::vector<uint8_t>* out_;
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
};

// Reads past the end of its buffer as zero bytes and counts them, so a truncated or corrupt layer can never
// make it read out of bounds; the caller checks overrun() afterwards.
class RangeDecoder {
 public:
  RangeDecoder(const uint8_t* data, size_t size) : data_(data), end_(data + size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next_byte();
  }

  int bit(BitModel& m) {
    uint32_t bound = (range_ >> kProbBits) * m.p;
    int b;
    if (code_ < bound) {
      range_ = bound;
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      b = 1;
    }
    m.update(b);
    normalize();
    return b;
  }
  // The same decision without a branch on its outcome, for bits the caller uses as data (signs, label bits):
  // a nearly equiprobable bit costs a branch misprediction in bit(), none here. Same state and model updates.
  int data_bit(BitModel& m) {
    const uint32_t p = m.p;
    const uint32_t bound = (range_ >> kProbBits) * p;
    const uint32_t mask = 0u - uint32_t(code_ >= bound);
    code_ -= bound & mask;
    range_ = (bound & ~mask) | ((range_ - bound) & mask);
    const uint32_t p1 = p - (p >> kAdaptShift), p0 = p + ((kProbOne - p) >> kAdaptShift);
    m.p = uint16_t((p0 & ~mask) | (p1 & mask));
    normalize();
    return int(mask & 1u);
  }
  uint32_t direct(int count) {
    uint32_t value = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      uint32_t b = code_ >= range_ ? 1u : 0u;
      code_ -= range_ & (0u - b);
      value = (value << 1) | b;
      normalize();
    }
    return value;
  }
  // More bytes were consumed than the layer holds (beyond the flush slack): the layer is corrupt.
  bool overrun() const { return overrun_bytes_ > 0; }

 private:
  uint8_t next_byte() {
    if (data_ < end_) return *data_++;
    ++overrun_bytes_;
    return 0;
  }
  void normalize() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
  }

  const uint8_t* data_;
  const uint8_t* end_;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t overrun_bytes_ = 0;
};

}  // namespace tdct
