// Base64 (RFC 4648, '+' '/' alphabet, '=' padding) for the binary arrays of VTU files: a
// streaming encoder for the writer and a decoder for the reader.
#pragma once
#include <cstddef>
#include <ostream>
#include <string>
#include <vector>

namespace pfem {

// Streaming encoder: bytes arrive in arbitrary chunks, at most two are carried over between
// calls, and the text goes to the stream through a fixed-size character buffer.
class Base64Encoder {
 public:
  explicit Base64Encoder(std::ostream& os) : os_(os) {}

  void write(const void* data, std::size_t n);
  // Pads the final partial triple and hands everything to the stream. The encoder may then
  // start a new, separately padded block.
  void finish();

 private:
  static constexpr std::size_t kBufSize = 1 << 16;
  std::ostream& os_;
  unsigned char pending_[3] = {0, 0, 0};
  int n_pending_ = 0;
  char buf_[kBufSize];
  std::size_t used_ = 0;

  void emit_triple(const unsigned char* b);
  void put(char c);
  void flush();
};

// The whole of data in one block.
std::string base64_encode(const void* data, std::size_t n);

// Decodes text[from, to), skipping white space. Works group by group, so that separately padded
// blocks one after the other (a VTU array's size header, then its data) decode too. Throws
// InputError "<where>: ..." on a character outside the alphabet, misplaced padding or a
// truncated group.
std::vector<unsigned char> base64_decode(const std::string& text, std::size_t from,
                                         std::size_t to, const std::string& where);

}  // namespace pfem
