#pragma once
// The report as one document model, rendered twice: to Markdown (report.md) and to HTML
// (index.html). What the report says is built once (report_content.cpp); how each form
// writes it is the renderers' (render.cpp). Text is plain in the model and escaped per form.

#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

namespace qmpc::reports::doc {

/// A run of text in one style.
struct span {
  enum class style { text, code, emphasis, link };
  style kind = style::text;
  std::string text;
  std::string href; ///< links only
};
using inline_text = std::vector<span>;

inline span text(std::string t) { return {span::style::text, std::move(t), {}}; }
inline span code(std::string t) { return {span::style::code, std::move(t), {}}; }
inline span emphasis(std::string t) { return {span::style::emphasis, std::move(t), {}}; }
inline span link(std::string t, std::string href) {
  return {span::style::link, std::move(t), std::move(href)};
}

/// A table: cells are plain text.
struct table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string caption; ///< under the table
};

/// A Vega-Lite plot: drawn in HTML, left out of Markdown (which points to index.html).
struct plot {
  std::string title;
  nlohmann::json spec;
};

struct block {
  enum class kind {
    heading,       ///< level 1..3
    paragraph,     ///< text
    note,          ///< text, set smaller
    bullets,       ///< items
    table,         ///< tbl
    plot,          ///< plt
    section_begin, ///< a scenario's part; id names it
    section_end,
    navigation ///< items: links to the sections
  };
  kind k = kind::paragraph;
  int level = 0;
  std::string id;
  inline_text content;
  std::vector<inline_text> items;
  table tbl;
  plot plt;
};

struct document {
  std::string title;
  std::vector<block> blocks;

  void heading(int level, std::string t, std::string id = {}) {
    block b{block::kind::heading, level, std::move(id), {text(std::move(t))}, {}, {}, {}};
    blocks.push_back(std::move(b));
  }
  void paragraph(inline_text t) { add(block::kind::paragraph, std::move(t)); }
  void note(inline_text t) { add(block::kind::note, std::move(t)); }
  void bullets(std::vector<inline_text> items) {
    block b;
    b.k = block::kind::bullets;
    b.items = std::move(items);
    blocks.push_back(std::move(b));
  }
  void add_table(table t) {
    block b;
    b.k = block::kind::table;
    b.tbl = std::move(t);
    blocks.push_back(std::move(b));
  }
  void add_plot(plot p) {
    block b;
    b.k = block::kind::plot;
    b.plt = std::move(p);
    blocks.push_back(std::move(b));
  }
  void section(std::string id) {
    block b;
    b.k = block::kind::section_begin;
    b.id = std::move(id);
    blocks.push_back(std::move(b));
  }
  void end_section() {
    block b;
    b.k = block::kind::section_end;
    blocks.push_back(std::move(b));
  }
  void navigation(std::vector<inline_text> links) {
    block b;
    b.k = block::kind::navigation;
    b.items = std::move(links);
    blocks.push_back(std::move(b));
  }

private:
  void add(block::kind k, inline_text t) {
    block b;
    b.k = k;
    b.content = std::move(t);
    blocks.push_back(std::move(b));
  }
};

/// The two renderings. `plot_library` and the assets are inlined into the HTML.
std::string to_markdown(const document& d);
std::string to_html(const document& d, const std::string& plot_library);
/// A table as plain text for a terminal: columns padded to their widest cell (the first left,
/// the others right), then the caption.
std::string to_plain_text(const table& t);

} // namespace qmpc::reports::doc
