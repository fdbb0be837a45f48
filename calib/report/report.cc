#include "calib/report/report.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <regex>
#include <sstream>

#include "calib/report/svg.h"
#include "datasets/io/json_reader.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Escaped text with its in-report links "[words](#anchor)" made HTML links and "**words**" bold.
std::string Inline(const std::string& s) {
  static const std::regex kLink("\\[([^\\[\\]]+)\\]\\(#([^()\\s]+)\\)");
  static const std::regex kBold("\\*\\*([^*]+)\\*\\*");
  return std::regex_replace(
      std::regex_replace(Escape(s), kLink, "<a href=\"#$2\">$1</a>"), kBold, "<strong>$1</strong>");
}

const char* ToneClass(Report::Tone tone) {
  switch (tone) {
    case Report::Tone::kGood:
      return "status good";
    case Report::Tone::kCaution:
      return "status caution";
    case Report::Tone::kBad:
      return "status bad";
    default:
      return "status";
  }
}

std::string ReadFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

constexpr const char* kStyle =
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
    "table{border-collapse:collapse;margin:1em 0;font-size:14px}"
    "th,td{border:1px solid #bbb;padding:3px 8px;text-align:left}th{background:#eee}"
    "td{font-variant-numeric:tabular-nums}img{max-width:100%;display:block;margin:1em 0}"
    ".strong{font-weight:bold;color:#a00}"
    ".status{font-weight:bold;font-size:1.15em;padding:6px 10px;border-left:6px solid #888;background:#f4f4f4}"
    ".good{border-color:#2a7a2a}.caution{border-color:#c80}.bad{border-color:#a00;color:#a00}";

// After load, record what rendered, for people debugging and for the browser test.
constexpr const char* kProbe =
    "<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
    "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
    "document.body.setAttribute('data-images',im.length);"
    "document.body.setAttribute('data-images-loaded',ok);"
    "document.body.setAttribute('data-tables',document.getElementsByTagName('table').length);});</script>";

}  // namespace

void Report::Heading(int level, const std::string& text) {
  Block b;
  b.kind = Block::kHeading;
  b.level = level;
  b.text = text;
  blocks_.push_back(b);
}

void Report::Paragraph(const std::string& text, bool strong) {
  Block b;
  b.strong = strong;
  b.text = text;
  blocks_.push_back(b);
}

void Report::Status(const std::string& text, Tone tone) {
  Block b;
  b.strong = true;
  b.tone = tone;
  b.text = text;
  blocks_.push_back(b);
}

std::string Report::Anchor(const std::string& heading) {
  std::string out;
  for (char c : heading) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '_' || u >= 0x80) {
      out += static_cast<char>(std::tolower(u));
    } else if (c == ' ') {
      out += '-';
    }
  }
  return out;
}

void Report::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  Block b;
  b.kind = Block::kTable;
  b.header = header;
  b.rows = rows;
  blocks_.push_back(b);
}

void Report::List(const std::vector<std::string>& items) {
  Block b;
  b.kind = Block::kList;
  b.items = items;
  blocks_.push_back(b);
}

void Report::Image(const std::string& id, const std::string& file, const std::string& alt) {
  Block b;
  b.kind = Block::kImage;
  b.id = id;
  b.file = file;
  b.text = alt;
  blocks_.push_back(b);
}

std::string Report::Markdown() const {
  std::ostringstream md;
  md << "# " << title_ << "\n\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::kHeading:
        md << std::string(b.level + 1, '#') << " " << b.text << "\n\n";
        break;
      case Block::kParagraph:
        md << (b.strong ? "**" + b.text + "**" : b.text) << "\n\n";
        break;
      case Block::kTable:
        md << "|";
        for (const std::string& h : b.header) md << " " << h << " |";
        md << "\n|";
        for (size_t i = 0; i < b.header.size(); ++i) md << "---|";
        md << "\n";
        for (const auto& row : b.rows) {
          md << "|";
          for (const std::string& cell : row) md << " " << cell << " |";
          md << "\n";
        }
        md << "\n";
        break;
      case Block::kList:
        for (const std::string& item : b.items) md << "- " << item << "\n";
        md << "\n";
        break;
      case Block::kImage:
        md << "![" << b.text << "](" << b.file << ")\n\n";
        break;
    }
  }
  return md.str();
}

std::string Report::Html(const std::filesystem::path& dir) const {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << Escape(title_) << "</title><style>"
    << kStyle << "</style></head>\n<body>\n<h1>" << Escape(title_) << "</h1>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::kHeading:
        h << "<h" << b.level + 1 << " id=\"" << Escape(Anchor(b.text)) << "\">" << Escape(b.text) << "</h"
          << b.level + 1 << ">\n";
        break;
      case Block::kParagraph:
        h << "<p"
          << (b.tone != Tone::kPlain ? std::string(" class=\"") + ToneClass(b.tone) + "\""
              : b.strong             ? std::string(" class=\"strong\"")
                                     : std::string())
          << ">" << Inline(b.text) << "</p>\n";
        break;
      case Block::kTable:
        h << "<table><thead><tr>";
        for (const std::string& c : b.header) h << "<th>" << Escape(c) << "</th>";
        h << "</tr></thead><tbody>\n";
        for (const auto& row : b.rows) {
          h << "<tr>";
          for (const std::string& c : row) h << "<td>" << Escape(c) << "</td>";
          h << "</tr>\n";
        }
        h << "</tbody></table>\n";
        break;
      case Block::kList:
        h << "<ul>";
        for (const std::string& item : b.items) h << "<li>" << Inline(item) << "</li>";
        h << "</ul>\n";
        break;
      case Block::kImage:
        h << "<img id=\"" << Escape(b.id) << "\" alt=\"" << Escape(b.text) << "\" src=\"data:"
          << (b.file.size() > 4 && b.file.substr(b.file.size() - 4) == ".svg" ? "image/svg+xml" : "image/png")
          << ";base64,"
          << Base64(ReadFile(dir / b.file)) << "\">\n";
        break;
    }
  }
  h << kProbe << "\n</body></html>\n";
  return h.str();
}

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 18; k >= 0; k -= 6) out += kAlphabet[(v >> k) & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

ReportPlots DrawReportPlots(const nlohmann::json& data, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  TestHoldPoint("plots");
  ReportPlots plots;
  const fs::path plot_dir = dir / "plots";
  fs::create_directories(plot_dir);
  auto write = [&](const char* name, const std::string& text) {
    ThrowIfInterrupted("drawing the plots");
    WriteTextFile(plot_dir / name, text);
    plots.files.push_back(std::string("plots/") + name);
  };
  if (data.contains("errors") && !data["errors"].empty()) {
    // A panel per series, each in the unit its largest value fits (before
    // in mm and after in µm both readable; one shared axis showed the after
    // as a single bar).
    std::vector<svg::HistogramPanel> panels;
    for (const auto& e : data["errors"]) {
      std::vector<double> v = e["values"].get<std::vector<double>>();
      double largest = 0;
      for (double x : v) largest = std::max(largest, x);
      const bool um = largest < 1.0, m = largest >= 1e3;
      for (double& x : v) x *= um ? 1e3 : m ? 1e-3 : 1.0;
      panels.push_back({e["label"], std::string("error per sample [") + (um ? "µm" : m ? "m" : "mm") + "]", v});
    }
    write("errors.svg", svg::HistogramPanels("Error per sample (each panel on its own axis)", panels));
  }
  if (data.contains("singular_values") && !data["singular_values"].empty()) {
    const std::vector<double> s = data["singular_values"];
    const int rank = data.value("rank", 0);
    write("singular_values.svg",
          svg::LogBars("Singular value spectrum: rank " + std::to_string(rank) + " of " + std::to_string(s.size()),
                       "index i", "singular value (scaled Jacobian)", s, rank, data.value("tolerance", 0.0),
                       "rank tolerance"));
  }
  if (data.contains("correlation") && !data["correlation"]["names"].empty()) {
    write("correlation.svg", svg::Heatmap("Correlation of the identifiable parameters", data["correlation"]["names"],
                                          data["correlation"]["matrix"]));
  }
  return plots;
}

}  // namespace calib
