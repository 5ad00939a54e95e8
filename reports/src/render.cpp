// The two renderings of the report's document model, and the escaping of text for each.

#include "assets.hpp"
#include "document.hpp"

#include <qmpc/reports/report.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <vector>

namespace qmpc::reports {
namespace {

/// The HTML entity standing for `c`, or nullptr when `c` stands for itself.
const char* entity(char c, bool quotes) {
  switch (c) {
  case '&': return "&amp;";
  case '<': return "&lt;";
  case '>': return "&gt;";
  case '"': return quotes ? "&quot;" : nullptr;
  case '\'': return quotes ? "&#39;" : nullptr;
  default: return nullptr;
  }
}

} // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const char* e = entity(c, true);
    if (e != nullptr)
      out += e;
    else
      out += c;
  }
  return out;
}

std::string markdown_escape(const std::string& text) {
  constexpr std::string_view markup = "\\`*_[]|#!~";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const char* e = entity(c, false);
    if (c == '\n' || c == '\r') {
      out += ' ';
    } else if (markup.find(c) != std::string_view::npos) {
      out += '\\';
      out += c;
    } else if (e != nullptr) {
      out += e;
    } else {
      out += c;
    }
  }
  return out;
}

namespace doc {
namespace {

/// JSON inside <script type="application/json">: no '<', '>' or '&' can end the element.
std::string script_json(const nlohmann::json& j) {
  const std::string text = j.dump();
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
    case '<': out += "\\u003c"; break;
    case '>': out += "\\u003e"; break;
    case '&': out += "\\u0026"; break;
    default: out += c;
    }
  }
  return out;
}

/// Inline code in Markdown: a code span whose fence is longer than any run of backticks in it.
std::string markdown_code(const std::string& t) {
  std::size_t longest = 0, run = 0;
  for (const char c : t) {
    run = c == '`' ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  const std::string fence(longest + 1, '`');
  std::string body;
  for (const char c : t) {
    const char* e = c == '<' ? "&lt;" : (c == '>' ? "&gt;" : (c == '&' ? "&amp;" : nullptr));
    if (c == '\n' || c == '\r')
      body += ' ';
    else if (e != nullptr)
      body += e;
    else
      body += c;
  }
  return fence + body + fence;
}

std::string markdown(const inline_text& t) {
  std::string out;
  for (const span& s : t) {
    switch (s.kind) {
    case span::style::text: out += markdown_escape(s.text); break;
    case span::style::code: out += markdown_code(s.text); break;
    // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "*" + std::string
    case span::style::emphasis:
      out.append(1, '*').append(markdown_escape(s.text)).append(1, '*');
      break;
    case span::style::link:
      out.append(1, '[').append(markdown_escape(s.text)).append("](").append(s.href).append(1, ')');
      break;
    }
  }
  return out;
}

std::string html(const inline_text& t) {
  std::string out;
  for (const span& s : t) {
    switch (s.kind) {
    case span::style::text: out += html_escape(s.text); break;
    case span::style::code: out += "<code>" + html_escape(s.text) + "</code>"; break;
    case span::style::emphasis: out += "<em>" + html_escape(s.text) + "</em>"; break;
    case span::style::link:
      out += "<a href=\"" + html_escape(s.href) + "\">" + html_escape(s.text) + "</a>";
      break;
    }
  }
  return out;
}

std::string markdown(const table& t) {
  std::string out = "|";
  for (const auto& h : t.header) out.append(" ").append(markdown_escape(h)).append(" |");
  out += "\n|";
  for (std::size_t i = 0; i < t.header.size(); ++i) out += i == 0 ? " :-- |" : " --: |";
  out += "\n";
  for (const auto& r : t.rows) {
    out += "|";
    for (const auto& c : r) out.append(" ").append(markdown_escape(c)).append(" |");
    out += "\n";
  }
  if (!t.caption.empty()) out.append(1, '\n').append(markdown_escape(t.caption)).append(1, '\n');
  return out.append(1, '\n');
}

} // namespace

std::string to_plain_text(const table& t) {
  std::vector<std::size_t> width(t.header.size(), 0);
  const auto widen = [&](const std::vector<std::string>& row) {
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i)
      width[i] = std::max(width[i], row[i].size());
  };
  widen(t.header);
  for (const auto& r : t.rows) widen(r);
  const auto line = [&](const std::vector<std::string>& row) {
    std::string out;
    for (std::size_t i = 0; i < row.size() && i < width.size(); ++i) {
      const std::string pad(width[i] - row[i].size(), ' ');
      out += i == 0 ? row[i] + pad : "  " + pad + row[i];
    }
    return out + "\n";
  };
  std::string out = line(t.header);
  for (const auto& r : t.rows) out += line(r);
  if (!t.caption.empty()) out += "\n" + t.caption + "\n";
  return out;
}

namespace {

std::string html(const table& t) {
  std::string out = "<table>\n<thead><tr>";
  for (const auto& h : t.header) out += "<th>" + html_escape(h) + "</th>";
  out += "</tr></thead>\n<tbody>\n";
  for (const auto& r : t.rows) {
    out += "<tr>";
    for (const auto& cell : r) {
      const std::string cls =
          cell == "pass" || cell == "warn" || cell == "fail" ? " class=\"" + cell + "\"" : "";
      out += "<td" + cls + ">" + html_escape(cell) + "</td>";
    }
    out += "</tr>\n";
  }
  out += "</tbody></table>\n";
  if (!t.caption.empty()) out += "<p class=\"caption\">" + html_escape(t.caption) + "</p>\n";
  return out;
}

/// A library's own text could hold "</script"; it is split so that the element ends where meant.
std::string inline_script(std::string_view code) {
  std::string out;
  out.reserve(code.size());
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (code.compare(i, 8, "</script") == 0) {
      out += "<\\/script";
      i += 7;
    } else {
      out += code[i];
    }
  }
  return out;
}

} // namespace

std::string to_markdown(const document& d) {
  std::string md = "# " + markdown_escape(d.title) + "\n\n";
  for (const block& b : d.blocks) {
    switch (b.k) {
    case block::kind::heading:
      md +=
          std::string(static_cast<std::size_t>(b.level), '#') + " " + markdown(b.content) + "\n\n";
      break;
    case block::kind::paragraph:
    case block::kind::note: md += markdown(b.content) + "\n\n"; break;
    case block::kind::bullets:
      for (const inline_text& item : b.items) md += "- " + markdown(item) + "\n";
      md += "\n";
      break;
    case block::kind::table: md += markdown(b.tbl); break;
    case block::kind::plot: // drawn in index.html; named here, so that a heading is not empty
      md += "- " + markdown_escape(b.plt.title) + " (plotted in index.html)\n";
      if (&b == &d.blocks.back() || (&b + 1)->k != block::kind::plot) md += "\n";
      break;
    case block::kind::navigation:
    case block::kind::section_begin:
    case block::kind::section_end: break; // the page's navigation is index.html's
    }
  }
  return md;
}

std::string to_html(const document& d, const std::string& plot_library) {
  std::string body;
  std::string specs;
  int plots = 0;
  for (const block& b : d.blocks) {
    switch (b.k) {
    case block::kind::heading:
      body += fmt::format("<h{0}{1}>{2}</h{0}>\n", b.level,
                          b.id.empty() ? "" : " id=\"" + html_escape(b.id) + "\"", html(b.content));
      break;
    case block::kind::paragraph: body += "<p>" + html(b.content) + "</p>\n"; break;
    case block::kind::note: body += "<p class=\"note\">" + html(b.content) + "</p>\n"; break;
    case block::kind::bullets:
      body += "<ul>\n";
      for (const inline_text& item : b.items) body += "<li>" + html(item) + "</li>\n";
      body += "</ul>\n";
      break;
    case block::kind::table: body += html(b.tbl); break;
    case block::kind::plot:
      ++plots;
      body += fmt::format("<div class=\"plot\" id=\"plot-{0}\" data-spec=\"spec-{0}\" "
                          "aria-label=\"{1}\"></div>\n",
                          plots, html_escape(b.plt.title));
      specs += fmt::format("<script type=\"application/json\" id=\"spec-{}\">{}</script>\n", plots,
                           script_json(b.plt.spec));
      break;
    case block::kind::section_begin: body += "<section id=\"" + html_escape(b.id) + "\">\n"; break;
    case block::kind::section_end: body += "</section>\n"; break;
    case block::kind::navigation:
      body += "<nav><p>";
      for (std::size_t i = 0; i < b.items.size(); ++i) body += (i ? " · " : "") + html(b.items[i]);
      body += "</p></nav>\n";
      break;
    }
  }
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
         html_escape(d.title) + "</title>\n<style>\n" + std::string(assets::report_css()) +
         "</style>\n</head>\n<body>\n<h1>" + html_escape(d.title) + "</h1>\n" + body + specs +
         "<script>" + inline_script(plot_library) + "</script>\n<script>\n" +
         inline_script(assets::report_js()) + "</script>\n</body>\n</html>\n";
}

} // namespace doc
} // namespace qmpc::reports
