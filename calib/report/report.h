// The reports people read: one document model rendered both as Markdown
// (report.md) and as a self-contained HTML page (report.html, images inlined
// as data URIs), and the plots drawn by matplotlib (calib/report_plots.py,
// embedded in the binary) when python3-matplotlib is installed.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace calib {

class Report {
 public:
  explicit Report(std::string title) : title_(std::move(title)) {}
  void Heading(int level, const std::string& text);
  void Paragraph(const std::string& text, bool strong = false);
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void List(const std::vector<std::string>& items);
  // `file` relative to the report's folder; it must exist when rendering HTML.
  void Image(const std::string& id, const std::string& file, const std::string& alt);

  std::string Markdown() const;
  // Inlines images from `dir`; the page needs no network and no other file.
  std::string Html(const std::filesystem::path& dir) const;

 private:
  struct Block {
    enum Kind { kHeading, kParagraph, kTable, kList, kImage } kind = kParagraph;
    int level = 0;
    bool strong = false;
    std::string text, id, file;
    std::vector<std::string> header, items;
    std::vector<std::vector<std::string>> rows;
  };
  std::string title_;
  std::vector<Block> blocks_;
};

struct ReportPlots {
  std::vector<std::string> files;  // written PNGs, relative to the report folder
  std::string note;                // why there are no plots, when there are none
};

// Runs the plotting script on `data` (see report_plots.py) with `python`
// (empty: /usr/bin/python3, whose matplotlib Debian installs, then python3 on
// PATH) and writes PNGs into dir/plots. Without python3 + matplotlib it
// returns no files and a note.
ReportPlots DrawReportPlots(const nlohmann::json& data,
                            const std::filesystem::path& dir,
                            const std::string& python = "");

std::string Base64(const std::string& bytes);

}  // namespace calib
