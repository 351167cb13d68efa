#include "pfem/common/text_escape.hpp"

#include <cctype>
#include <cstring>
#include <utility>

namespace pfem {

namespace {

// The five predefined XML entities, used both ways so the writer and the reader agree.
const std::pair<char, const char*> kXmlEntities[] = {
    {'&', "&amp;"}, {'<', "&lt;"}, {'>', "&gt;"}, {'"', "&quot;"}, {'\'', "&apos;"}};

}  // namespace

std::string csv_field(const std::string& s) {
  // Surrounding blanks would be trimmed by the reader, a leading '#' read as a comment line.
  const bool padded = !s.empty() && (std::isspace(static_cast<unsigned char>(s.front())) ||
                                     std::isspace(static_cast<unsigned char>(s.back())));
  if (s.find_first_of(",\"\n\r") == std::string::npos && !padded && (s.empty() || s[0] != '#'))
    return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string markdown_escape(const std::string& s, bool stars) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (stars && c == '*') out += "\\*";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    const char* entity = nullptr;
    for (const auto& [plain, ent] : kXmlEntities)
      if (c == plain) entity = ent;
    if (entity) out += entity;
    else out += c;
  }
  return out;
}

std::string xml_unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool hit = false;
    for (const auto& [plain, ent] : kXmlEntities)
      if (s.compare(i, std::strlen(ent), ent) == 0) {
        out += plain, i += std::strlen(ent), hit = true;
        break;
      }
    if (!hit) out += s[i++];
  }
  return out;
}

}  // namespace pfem
