// Skin-touch dataset loading: CSV problems are reported with file, line and
// column; nothing is silently dropped.
#include <gtest/gtest.h>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/skin_touch_dataset.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::Source;
using test::WriteFile;

const char* kHeader =
    "torso_pitch,torso_roll,torso_yaw,r_shoulder_pitch,r_shoulder_roll,r_shoulder_yaw,r_elbow,"
    "r_wrist_prosup,r_wrist_pitch,r_wrist_yaw,l_shoulder_pitch,l_shoulder_roll,l_shoulder_yaw,"
    "l_elbow,l_wrist_prosup,taxels";
const char* kRow = "0,0,0,-0.5,0.5,0.3,1.0,0,0,0,-0.5,0.5,0.3,1.0,0,12;13";

std::string LoadError(const std::string& csv, const std::string& meta_extra = "") {
  const auto dir = ScratchDir("ds");
  WriteFile(dir / "samples.csv", csv);
  WriteFile(dir / "dataset.json",
            R"({"kind": "skin_touch", "touched_link": "l_wrist_prosup",
      "touching_frame": "r_index_tip", "samples": "samples.csv", "position_sigma_m": 0.001)" +
                meta_extra + "}");
  const RobotModel model = LoadRobotModel(Source("models/robots/icub_v1.json"));
  try {
    LoadSkinTouchDataset(dir / "dataset.json", model);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SkinTouchDataset, ValidFileLoadsWithMeanTaxelPosition) {
  const auto dir = ScratchDir("ds");
  WriteFile(dir / "samples.csv", std::string(kHeader) + "\n" + kRow + "\n");
  WriteFile(dir / "dataset.json", R"({"kind": "skin_touch", "touched_link": "l_wrist_prosup",
      "touching_frame": "r_index_tip", "samples": "samples.csv", "position_sigma_m": 0.001})");
  const RobotModel model = LoadRobotModel(Source("models/robots/icub_v1.json"));
  const SkinTouchDataset ds = LoadSkinTouchDataset(dir / "dataset.json", model);
  ASSERT_EQ(ds.samples.size(), 1u);
  int p, t12, t13;
  ASSERT_TRUE(model.FindTaxel(12, &p, &t12));
  ASSERT_TRUE(model.FindTaxel(13, &p, &t13));
  const Eigen::Vector3d mean = 0.5 * (model.skin[p].taxels[t12].position + model.skin[p].taxels[t13].position);
  EXPECT_LT((ds.samples[0].p_s - mean).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(ds.samples[0].q[model.VariableIndex("r_elbow")], 1.0);
  EXPECT_EQ(ds.samples[0].line, 2);
}

TEST(SkinTouchDataset, EmptyOutputForValidInput) {
  EXPECT_EQ(LoadError(std::string(kHeader) + "\n" + kRow + "\n"), "");
}

TEST(SkinTouchDataset, MissingJointColumnIsNamed) {
  std::string header = kHeader;
  header.replace(header.find("r_elbow,"), 8, "");
  std::string row = kRow;
  row.replace(row.find("1.0,"), 4, "");
  const std::string e = LoadError(header + "\n" + row + "\n");
  EXPECT_NE(e.find("missing joint column 'r_elbow'"), std::string::npos) << e;
}

TEST(SkinTouchDataset, MissingTaxelColumnIsNamed) {
  std::string header = kHeader;
  header.resize(header.rfind(','));
  std::string row = kRow;
  row.resize(row.rfind(','));
  EXPECT_NE(LoadError(header + "\n" + row + "\n").find("missing column 'taxels'"), std::string::npos);
}

TEST(SkinTouchDataset, NanIsRejectedWithLineAndColumn) {
  std::string row = kRow;
  row.replace(row.find("1.0,"), 3, "nan");
  const std::string e = LoadError(std::string(kHeader) + "\n" + kRow + "\n" + row + "\n");
  EXPECT_NE(e.find("samples.csv: line 3, column 'r_elbow': expected a finite number, got 'nan'"), std::string::npos)
      << e;
}

TEST(SkinTouchDataset, AngleOutsideLimitsSuggestsUnits) {
  std::string row = kRow;
  row.replace(row.find("1.0,"), 4, "57.3,");
  const std::string e = LoadError(std::string(kHeader) + "\n" + row + "\n");
  EXPECT_NE(e.find("line 2, column 'r_elbow': 57.3 rad is outside the joint limits"), std::string::npos) << e;
  EXPECT_NE(e.find("radians"), std::string::npos) << e;
}

TEST(SkinTouchDataset, UnknownTaxelAndUnknownColumnAreErrors) {
  std::string row = kRow;
  row.replace(row.find("12;13"), 5, "12;9999");
  EXPECT_NE(LoadError(std::string(kHeader) + "\n" + row + "\n").find("unknown taxel id 9999"), std::string::npos);
  EXPECT_NE(LoadError(std::string(kHeader) + ",bogus\n" + kRow + ",1\n").find("unknown column 'bogus'"),
            std::string::npos);
}

TEST(SkinTouchDataset, RaggedRowAndEmptyFileAreErrors) {
  EXPECT_NE(LoadError(std::string(kHeader) + "\n0,0,0\n").find("line 2: expected 16 columns, got 3"),
            std::string::npos);
  EXPECT_NE(LoadError("").find("empty file"), std::string::npos);
  EXPECT_NE(LoadError(std::string(kHeader) + "\n").find("no samples"), std::string::npos);
}

TEST(SkinTouchDataset, UnknownMetadataKeyIsAnError) {
  const std::string e = LoadError(std::string(kHeader) + "\n" + kRow + "\n", R"(, "sigma": 1)");
  EXPECT_NE(e.find("dataset.json: sigma: unknown key"), std::string::npos) << e;
}

}  // namespace
}  // namespace calib
