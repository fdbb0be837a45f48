// The run's pictures of where things are (SVG by calib/report/svg.h, into
// plots/ and, inlined, into report.html): each sample's error where it was
// taken, before and after, in a top (x-y) and a side (x-z) view of the robot's
// root frame; each sample's leverage, over the samples and in those views; the
// predicted accuracy of each measured frame over the job's workspace; and the
// errors over the skin patches and the planes the samples touched. They only
// draw RunFindings (calib/analysis/findings.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "calib/analysis/findings.h"
#include "calib/report/report.h"

namespace calib {

struct Picture {
  std::string file;     // relative to the report's folder (plots/...)
  std::string id;       // the image's id in report.html
  std::string caption;  // what it shows, for the report
};

// Draws them into dir/plots; `notes` say what is not drawn and why (a
// dataset whose kind measures no frame at a path's end).
std::vector<Picture> DrawRunPictures(const CalibrationProblem& problem,
                                     const AnalyzedRun& run,
                                     const RunFindings& findings,
                                     const std::filesystem::path& dir,
                                     std::vector<std::string>* notes);

// A section "Pictures" of the report: each picture with its caption.
// The heading of the pictures' section (the verdict links to it).
inline constexpr const char* kPicturesHeading = "Pictures: where the errors, the information and the accuracy are";
Report PicturesSection(const std::vector<Picture>& pictures, const std::vector<std::string>& notes);

}  // namespace calib
