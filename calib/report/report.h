// The reports people read: one document model rendered both as Markdown
// (report.md) and as a self-contained HTML page (report.html, images inlined
// as data URIs), and its plots, drawn as SVG by calib/report/svg.h.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace calib {

// Text may link to a heading of the same report as "[words](#anchor)",
// anchor = Anchor(heading text); report.md keeps it as Markdown, report.html
// makes it a link (every heading carries its anchor as id).
class Report {
 public:
  // How a status line reads: plain, good (usable), caution (usable with care), bad (not usable).
  enum class Tone { kPlain, kGood, kCaution, kBad };

  explicit Report(std::string title) : title_(std::move(title)) {}
  void Heading(int level, const std::string& text);
  void Paragraph(const std::string& text, bool strong = false);
  // A line set apart (bold, coloured by `tone` in HTML): a verdict's status.
  void Status(const std::string& text, Tone tone);
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void List(const std::vector<std::string>& items);
  // `file` relative to the report's folder; it must exist when rendering HTML.
  void Image(const std::string& id, const std::string& file, const std::string& alt);
  // Another document's blocks after this one's (its title is dropped).
  void Append(const Report& other) { blocks_.insert(blocks_.end(), other.blocks_.begin(), other.blocks_.end()); }

  // The anchor of a heading, as GitHub makes it: lower case, spaces to '-',
  // punctuation dropped ("End-effector error [mm]" -> "end-effector-error-mm").
  static std::string Anchor(const std::string& heading);

  std::string Markdown() const;
  // Inlines images from `dir`; the page needs no network and no other file.
  std::string Html(const std::filesystem::path& dir) const;

 private:
  struct Block {
    enum Kind { kHeading, kParagraph, kTable, kList, kImage } kind = kParagraph;
    int level = 0;
    bool strong = false;
    Tone tone = Tone::kPlain;  // a status line when not kPlain
    std::string text, id, file;
    std::vector<std::string> header, items;
    std::vector<std::vector<std::string>> rows;
  };
  std::string title_;
  std::vector<Block> blocks_;
};

struct ReportPlots {
  std::vector<std::string> files;  // written SVGs, relative to the report folder
  std::string note;                // why there are no plots, when there are none
};

// Draws the plots of `data` as SVG into dir/plots: "errors" [{label, values
// [mm]}] -> errors.svg, "singular_values", "tolerance", "rank" ->
// singular_values.svg, "correlation" {names, matrix} -> correlation.svg.
ReportPlots DrawReportPlots(const nlohmann::json& data, const std::filesystem::path& dir);

std::string Base64(const std::string& bytes);

}  // namespace calib
