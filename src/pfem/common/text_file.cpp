#include "pfem/common/text_file.hpp"

#include "pfem/common/types.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace pfem {

std::string temporary_path(const std::string& path) { return path + ".tmp"; }

void replace_file(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + reason);
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& body) {
  const std::string tmp = temporary_path(path);
  {
    std::ofstream os;
    // A large stream buffer: VTU files are written in big sequential chunks.
    std::unique_ptr<char[]> iobuf(new char[1 << 20]);
    os.rdbuf()->pubsetbuf(iobuf.get(), 1 << 20);
    os.open(tmp, std::ios::binary | std::ios::trunc);
    if (!os) {
      throw std::runtime_error("cannot open '" + tmp + "' for writing (output file '" + path +
                               "'): " + std::strerror(errno));
    }
    try {
      body(os);
    } catch (...) {
      os.close();
      std::remove(tmp.c_str());
      throw;
    }
    os.flush();
    const bool ok = static_cast<bool>(os);
    os.close();
    if (!ok || os.fail()) {
      std::remove(tmp.c_str());
      throw std::runtime_error("write error on '" + tmp + "' (output file '" + path + "')");
    }
  }
  replace_file(tmp, path);
}

void write_text_atomic(const std::string& path, const std::string& text) {
  write_file_atomic(path, [&](std::ostream& os) { os << text; });
}

bool try_read_text_file(const std::string& path, std::string& text) {
  std::ifstream is(path, std::ios::binary);
  if (!is) return false;
  std::ostringstream ss;
  ss << is.rdbuf();
  text = ss.str();
  return !is.bad();
}

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw InputError(path + ": cannot open " + what);
  std::ostringstream ss;
  ss << is.rdbuf();
  if (is.bad()) throw InputError(path + ": cannot read " + what);
  return ss.str();
}

}  // namespace pfem
