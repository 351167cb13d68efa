// Escaping of text put into the files the program writes: CSV fields, markdown, XML attributes.
#pragma once
#include <string>

namespace pfem {

// A CSV field as read_csv_table (io/curve_plot.hpp) reads it back: quoted, with inner quotes
// doubled, when it holds a separator, a quote, a line break, surrounding blanks or a leading '#'.
std::string csv_field(const std::string& s);

// Text for a markdown table cell or line: '|' escaped, line breaks as blanks; '*' escaped too
// when `stars` (so that a name like a*b is not read as emphasis).
std::string markdown_escape(const std::string& s, bool stars = true);

// XML attribute text with & < > " ' as entities, and back.
std::string xml_escape(const std::string& s);
std::string xml_unescape(const std::string& s);

}  // namespace pfem
