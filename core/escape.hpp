// Escaping of strings from input files (labels, names, descriptions) where
// they reach another language: HTML text and attributes, SVG/XML, JSON
// inlined in an HTML <script>, Markdown table cells, CSV fields
// (docs/reliability.md, "Escaping").
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace foresight {

/// HTML or XML text and attribute values: & < > " ' as entities; control
/// characters other than tab, LF and CR, which XML 1.0 forbids (an SVG with
/// one does not load), become U+FFFD; invalid UTF-8 is replaced too.
std::string html_escape(std::string_view s);

/// `j` as JSON fit for inlining inside <script>...</script>: every '<', '>'
/// and '&' as \u003c, \u003e, \u0026 (so neither "</script>", "<!--" nor
/// "-->" can occur) and U+2028, U+2029 as \u2028, \u2029; invalid UTF-8 in
/// strings replaced by U+FFFD.
std::string script_json(const nlohmann::json& j);

/// One Markdown table cell: '|' as "\|", line breaks (CR, LF) as a space,
/// other control characters dropped, invalid UTF-8 replaced.
std::string markdown_cell(std::string_view s);

/// One CSV field (RFC 4180): in double quotes, quotes doubled, when it has
/// a comma, quote, CR or LF.
std::string csv_field(std::string_view s);

/// Why `label` cannot name a method, configuration or variant: "" when it
/// can; else "is empty", "is not valid UTF-8", "holds a control character"
/// (a NUL once cut "A\u0000x" to "A" in the database) or "begins or ends
/// with white space".
std::string label_problem(std::string_view label);

/// A label as compared for uniqueness: runs of white space as one space.
std::string normalised_label(std::string_view label);

/// Replaces invalid UTF-8 sequences by U+FFFD.
std::string valid_utf8(std::string_view s);

}  // namespace foresight
