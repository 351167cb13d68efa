#include "pfem/io/base64.hpp"

#include "pfem/common/types.hpp"

#include <cctype>
#include <cstdint>
#include <sstream>

namespace pfem {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// 6-bit value of a character, -2 for the padding '=', -1 for anything else.
int value_of(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  if (c == '=') return -2;
  return -1;
}

}  // namespace

void Base64Encoder::write(const void* data, std::size_t n) {
  auto* p = static_cast<const unsigned char*>(data);
  // Complete a triple left over from the previous call.
  while (n_pending_ > 0 && n_pending_ < 3 && n > 0) {
    pending_[n_pending_++] = *p++;
    --n;
  }
  if (n_pending_ == 3) {
    emit_triple(pending_);
    n_pending_ = 0;
  }
  while (n >= 3) {
    emit_triple(p);
    p += 3;
    n -= 3;
  }
  for (; n > 0; --n) pending_[n_pending_++] = *p++;
}

void Base64Encoder::finish() {
  if (n_pending_ > 0) {
    unsigned char b[3] = {pending_[0], n_pending_ > 1 ? pending_[1] : (unsigned char)0, 0};
    const std::uint32_t v = (std::uint32_t(b[0]) << 16) | (std::uint32_t(b[1]) << 8);
    put(kAlphabet[(v >> 18) & 63]);
    put(kAlphabet[(v >> 12) & 63]);
    put(n_pending_ > 1 ? kAlphabet[(v >> 6) & 63] : '=');
    put('=');
    n_pending_ = 0;
  }
  flush();
}

void Base64Encoder::emit_triple(const unsigned char* b) {
  if (used_ + 4 > kBufSize) flush();
  const std::uint32_t v = (std::uint32_t(b[0]) << 16) | (std::uint32_t(b[1]) << 8) | b[2];
  buf_[used_++] = kAlphabet[(v >> 18) & 63];
  buf_[used_++] = kAlphabet[(v >> 12) & 63];
  buf_[used_++] = kAlphabet[(v >> 6) & 63];
  buf_[used_++] = kAlphabet[v & 63];
}

void Base64Encoder::put(char c) {
  if (used_ + 1 > kBufSize) flush();
  buf_[used_++] = c;
}

void Base64Encoder::flush() {
  os_.write(buf_, static_cast<std::streamsize>(used_));
  used_ = 0;
}

std::string base64_encode(const void* data, std::size_t n) {
  std::ostringstream os;
  Base64Encoder enc(os);
  enc.write(data, n);
  enc.finish();
  return os.str();
}

std::vector<unsigned char> base64_decode(const std::string& text, std::size_t from,
                                         std::size_t to, const std::string& where) {
  std::vector<unsigned char> out;
  out.reserve((to - from) * 3 / 4);
  int group[4], n = 0;
  for (std::size_t i = from; i < to; ++i) {
    const int v = value_of(text[i]);
    if (v == -1) {
      if (std::isspace(static_cast<unsigned char>(text[i]))) continue;
      throw InputError(where + ": invalid base64 character");
    }
    group[n++] = v;
    if (n < 4) continue;
    n = 0;
    if (group[0] < 0 || group[1] < 0) throw InputError(where + ": bad base64 padding");
    out.push_back(static_cast<unsigned char>((group[0] << 2) | (group[1] >> 4)));
    if (group[2] >= 0)
      out.push_back(static_cast<unsigned char>(((group[1] & 15) << 4) | (group[2] >> 2)));
    if (group[2] >= 0 && group[3] >= 0)
      out.push_back(static_cast<unsigned char>(((group[2] & 3) << 6) | group[3]));
  }
  if (n != 0) throw InputError(where + ": truncated base64 data");
  return out;
}

}  // namespace pfem
