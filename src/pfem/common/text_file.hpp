// Whole files written so that a reader never sees half of one (ParaView polling a running
// simulation, a sweep reading its cases' summaries), and whole text files read back.
#pragma once
#include <functional>
#include <ostream>
#include <string>

namespace pfem {

// Where an atomic write puts its data before the rename: path + ".tmp".
std::string temporary_path(const std::string& path);

// Renames tmp over path (atomic on POSIX within one file system). On failure removes tmp and
// throws std::runtime_error.
void replace_file(const std::string& tmp, const std::string& path);

// Writes `body`'s output to temporary_path(path) (binary, with a large buffer), then
// replace_file(). If `body` throws or the write fails, the temporary is removed, `path` is left
// as it was and the error is passed on (write failures as std::runtime_error).
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& body);
void write_text_atomic(const std::string& path, const std::string& text);

// The whole file into `text`; false when it cannot be opened or read.
bool try_read_text_file(const std::string& path, std::string& text);
// The whole file; throws InputError "<path>: cannot open <what>" (or "cannot read <what>").
std::string read_text_file(const std::string& path, const std::string& what);

}  // namespace pfem
