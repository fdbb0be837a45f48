// Skin-touch datasets on disk: a JSON metadata file naming the robot, the
// touched link and the touching frame, a CSV of samples (joint angles in rad
// and the activated taxels), and optionally the simulated true robot with
// held-out configurations. Format: docs/formats.md.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "datasets/io/sample_io.h"
#include "models/robot_model.h"

namespace calib {

struct SkinTouchSample {
  std::vector<double> q;                              // every model variable [rad]; absent columns are 0
  std::vector<int> taxels;                            // activated taxel ids
  Eigen::Vector3d p_s = Eigen::Vector3d::Zero();      // the skin's contact estimate, touched link frame [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // mean outward normal of the activated taxels
  std::optional<Eigen::Matrix3d> covariance;          // the contact model's, when the dataset states one
  double weight = 1.0;
  int line = 0;  // CSV line, for messages
};

// How well the skin locates a contact (dataset.json "taxel_noise"): the error
// of its estimate along the skin (per tangent axis) and along the normal,
// and whether the mean of the activated taxels is moved onto the skin first.
struct TaxelNoise {
  double tangent_sigma_m = 0;
  double normal_sigma_m = 0;
  bool surface_correction = true;
  // How the skin fires (the contact model, with both): a contact is a point
  // within contact_offset_m of a taxel in its tangent plane, and every taxel
  // of the touched link closer than activation_radius_m fires. Then each
  // sample's contact is the mean of the contacts that fire exactly its taxels
  // (ContactPosterior), with their spread as its covariance: near a patch's
  // end, where the activation is cut by the edge, the mean of the taxels is
  // pulled inwards and this is not.
  std::optional<double> activation_radius_m;
  std::optional<double> contact_offset_m;
};

// The contacts that would fire exactly `taxels` under the contact model above
// (taxels of `model`'s patches on joint `touched_joint`), integrated on a fixed
// grid over each taxel's disc: their mean and covariance in the touched link's
// frame. None when no contact of the grid fires exactly these taxels (a
// contact the model does not describe).
// The contact model's two numbers (TaxelNoise).
struct ContactModel {
  double activation_radius_m = 0;
  double contact_offset_m = 0;
};
struct ContactDistribution {
  Eigen::Vector3d mean;
  Eigen::Matrix3d covariance;
};
std::optional<ContactDistribution> ContactPosterior(const RobotModel& model,
                                                    int touched_joint,
                                                    const std::vector<int>& taxels,
                                                    const ContactModel& contact);

struct SkinTouchDataset : SampleFiles<SkinTouchSample> {
  std::optional<TaxelNoise> taxel_noise;
  std::optional<double> encoder_sigma_rad;  // noise of the recorded angles
  std::string touched_link;                 // joint whose frame holds the touched taxels
  std::string touching_frame;               // frame that touches (a fingertip)
  nlohmann::json chains;                    // optional touched_chain / touching_chain, for people
  int outside_contact_model = 0;            // samples whose taxels no contact of the contact model fires
};

// Loads and checks a dataset against `model`: required columns present, no
// unknown columns, finite angles within the joint limits, known taxels on the
// touched link.
SkinTouchDataset LoadSkinTouchDataset(const std::filesystem::path& file, const RobotModel& model);

// p_s of a set of taxels: the mean of their positions (seed 000, II.C.1).
Eigen::Vector3d MeanTaxelPosition(const RobotModel& model, const std::vector<int>& taxels);

// The skin's estimate of a contact from its activated taxels: the mean of
// their positions and their mean normal; with `on_surface`, the mean moved
// along that normal onto the skin. The mean of points on a curved skin lies
// inside it by about the curvature times the spread squared over 2, and the
// taxels' tangent planes pass above the mean by as much outside it, so the
// skin lies halfway between (to second order, on a sphere or a cylinder).
struct SkinContact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};
SkinContact EstimateContact(const RobotModel& model, const std::vector<int>& taxels, bool on_surface);

// The covariance of that estimate: tangent_sigma^2 along the skin,
// normal_sigma^2 along `normal`.
Eigen::Matrix3d TaxelCovariance(const TaxelNoise& noise, const Eigen::Vector3d& normal);

// The samples CSV's own column, `taxels` (WriteSampleCsv writes one column per model
// variable before it and `weight` after it).
SampleColumns<SkinTouchSample> SkinTouchColumns();

}  // namespace calib
