// Text for XML and HTML documents (KML, SVG, the HTML report): the one escaper of the
// project's markup writers.
#pragma once

#include <string>

namespace imunav::io {

// `text` with the five characters XML predefines as entities replaced by them (& < > " '), so
// that it can stand in element content and in attribute values delimited by either quote. Other
// characters (UTF-8 bytes among them) are kept as they are.
std::string xml_escape(const std::string& text);

}  // namespace imunav::io
