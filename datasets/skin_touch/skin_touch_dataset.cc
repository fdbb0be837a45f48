#include "datasets/skin_touch/skin_touch_dataset.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "models/kinematic_path.h"
#include "problems/skin_touch/skin_touch_builder.h"

namespace calib {
namespace {

// "12;13;40": distinct non-negative ids, no empty item (a trailing ';' is an error).
std::vector<int> ParseTaxelIds(const CsvTable& table, size_t r, int c) {
  const std::string& cell = table.rows[r][c];
  if (cell.empty()) table.Fail(r, c, "no taxel ids");
  std::vector<int> ids;
  size_t begin = 0;
  while (true) {
    const size_t end = std::min(cell.find(';', begin), cell.size());
    long long id = 0;
    if (!ParseInteger(cell.substr(begin, end - begin), 0, 2147483647, &id)) {
      table.Fail(r, c, "expected taxel ids (integers from 0 to 2147483647) separated by ';', got '" + cell + "'");
    }
    if (std::find(ids.begin(), ids.end(), static_cast<int>(id)) != ids.end()) {
      table.Fail(r, c, "taxel id " + std::to_string(id) + " is listed twice in '" + cell + "'");
    }
    ids.push_back(static_cast<int>(id));
    if (end == cell.size()) break;
    begin = end + 1;
  }
  return ids;
}

std::vector<SkinTouchSample> ReadSamples(const std::filesystem::path& file,
                                         const RobotModel& model,
                                         const std::vector<int>& required_variables,
                                         int touched_joint,
                                         const std::optional<TaxelNoise>& noise) {
  const bool on_surface = noise && noise->surface_correction;
  const bool contact_model = noise && noise->activation_radius_m && noise->contact_offset_m;
  const CsvTable table = ReadCsv(file);
  const JointRows rows = ReadJointRows(table, model, required_variables, {"taxels"});
  const int taxel_col = table.Column("taxels");
  std::vector<SkinTouchSample> samples;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    SkinTouchSample s = JointSample<SkinTouchSample>(rows, r);
    s.line = rows.line[r];
    s.taxels = ParseTaxelIds(table, r, taxel_col);
    for (int id : s.taxels) {
      int p = -1, t = -1;
      if (!model.FindTaxel(id, &p, &t)) {
        table.Fail(r, taxel_col, "unknown taxel id " + std::to_string(id));
      }
      if (model.skin[p].link != touched_joint) {
        table.Fail(
            r,
            taxel_col,
            "taxel " + std::to_string(id) + " is on patch '" + model.skin[p].name + "', not on the touched link");
      }
    }
    const SkinContact c = EstimateContact(model, s.taxels, on_surface);
    s.p_s = c.point;
    s.normal = c.normal;
    if (contact_model) {
      const ContactModel contact{*noise->activation_radius_m, *noise->contact_offset_m};
      if (const std::optional<ContactDistribution> d = ContactPosterior(model, touched_joint, s.taxels, contact)) {
        s.p_s = d->mean;
        // Across the skin, the sensor's own stated noise on top (the grid's
        // discs are planes: their spread along the normal is small), and a
        // micrometre everywhere, so that a contact offset of 0 (a spread of
        // 0 along the skin) still whitens.
        s.covariance = d->covariance + noise->normal_sigma_m * noise->normal_sigma_m * c.normal * c.normal.transpose() +
                       1e-12 * Eigen::Matrix3d::Identity();
      }
    }
    samples.push_back(std::move(s));
  }
  return samples;
}

}  // namespace

SkinContact EstimateContact(const RobotModel& model, const std::vector<int>& taxels, bool on_surface) {
  SkinContact c;
  std::vector<const Taxel*> fired;
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  for (int id : taxels) {
    int p = -1, t = -1;
    model.FindTaxel(id, &p, &t);
    fired.push_back(&model.skin[p].taxels[t]);
    c.point += fired.back()->position;
    normal_sum += fired.back()->normal;
  }
  c.point /= static_cast<double>(fired.size());
  if (normal_sum.norm() > 1e-9) c.normal = normal_sum.normalized();
  if (!on_surface) return c;
  // Height along the mean normal of each taxel's tangent plane above the mean.
  double height = 0;
  int planes = 0;
  for (const Taxel* t : fired) {
    const double cos_angle = t->normal.dot(c.normal);
    if (cos_angle < 0.5) continue;  // a plane at more than 60 degrees says little
    height += t->normal.dot(t->position - c.point) / cos_angle;
    ++planes;
  }
  if (planes > 0) c.point += 0.5 * (height / planes) * c.normal;
  return c;
}

Eigen::Matrix3d TaxelCovariance(const TaxelNoise& noise, const Eigen::Vector3d& normal) {
  const Eigen::Matrix3d nn = normal * normal.transpose();
  return noise.tangent_sigma_m * noise.tangent_sigma_m * (Eigen::Matrix3d::Identity() - nn) +
         noise.normal_sigma_m * noise.normal_sigma_m * nn;
}

Eigen::Vector3d MeanTaxelPosition(const RobotModel& model, const std::vector<int>& taxels) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int id : taxels) {
    int p = -1, t = -1;
    model.FindTaxel(id, &p, &t);
    sum += model.skin[p].taxels[t].position;
  }
  return sum / static_cast<double>(taxels.size());
}

std::optional<ContactDistribution> ContactPosterior(const RobotModel& model,
                                                    int touched_joint,
                                                    const std::vector<int>& taxels,
                                                    const ContactModel& contact) {
  // The taxels that can fire: those of the touched link.
  std::vector<const Taxel*> pool;
  std::vector<int> ids;
  for (const SkinPatch& p : model.skin) {
    if (p.link != touched_joint) continue;
    for (const Taxel& t : p.taxels) {
      pool.push_back(&t);
      ids.push_back(t.id);
    }
  }
  std::vector<int> fired = taxels;
  std::sort(fired.begin(), fired.end());
  const Eigen::Vector3d centre = MeanTaxelPosition(model, taxels);
  const double reach = contact.activation_radius_m + contact.contact_offset_m;
  // Rings of equal area (radius ~ sqrt) and spokes, turned by half a spoke
  // from ring to ring: every point stands for the same share of a disc.
  constexpr int kRings = 16, kSpokes = 48;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum2 = Eigen::Matrix3d::Zero();
  long count = 0;
  std::vector<int> near, activated;
  for (const Taxel* source : pool) {
    // A contact fires every taxel of the set, so lies within the activation
    // radius of their mean... give or take the disc: a coarse first cut.
    if ((source->position - centre).norm() > reach) continue;
    near.clear();
    for (size_t k = 0; k < pool.size(); ++k) {
      if ((pool[k]->position - source->position).norm() < reach) near.push_back(static_cast<int>(k));
    }
    const Eigen::Vector3d u = source->normal.unitOrthogonal();
    const Eigen::Vector3d w = source->normal.cross(u);
    for (int i = 0; i < kRings; ++i) {
      const double r = contact.contact_offset_m * std::sqrt((i + 0.5) / kRings);
      for (int j = 0; j < kSpokes; ++j) {
        const double phi = 2 * M_PI * (j + 0.5 * (i % 2) + 0.25) / kSpokes;
        const Eigen::Vector3d c = source->position + r * (std::cos(phi) * u + std::sin(phi) * w);
        activated.clear();
        for (int k : near) {
          if ((pool[k]->position - c).norm() < contact.activation_radius_m) activated.push_back(ids[k]);
        }
        if (activated.size() != fired.size()) continue;
        std::sort(activated.begin(), activated.end());
        if (activated != fired) continue;
        sum += c;
        sum2 += c * c.transpose();
        ++count;
      }
    }
  }
  if (count < 3) return std::nullopt;
  ContactDistribution d;
  d.mean = sum / static_cast<double>(count);
  d.covariance = sum2 / static_cast<double>(count) - d.mean * d.mean.transpose();
  return d;
}

namespace {

// Optional chain names, for people; checked so that they cannot mislead.
nlohmann::json ReadChains(JsonObject& meta, const RobotModel& model, int touched, const Attachment& to) {
  nlohmann::json chains = nlohmann::json::object();
  for (const char* key : {"touched_chain", "touching_chain"}) {
    if (!meta.Has(key)) continue;
    const std::string chain = meta.String(key);
    const int c = model.ChainIndex(chain);
    if (c < 0) meta.Fail(key, "robot '" + model.name + "' has no chain '" + chain + "'");
    const std::vector<int>& joints = model.chains[c].joints;
    const int tip_joint = to.chain < 0 ? -1 : model.chains[to.chain].joints[to.num_links - 1];
    const int joint = std::string(key) == "touched_chain" ? touched : tip_joint;
    if (std::find(joints.begin(), joints.end(), joint) == joints.end()) {
      meta.Fail(key,
                "chain '" + chain + "' does not contain the " +
                    (std::string(key) == "touched_chain" ? "touched link" : "touching frame's link"));
    }
    chains[key] = chain;
  }
  return chains;
}

TaxelNoise ReadTaxelNoise(JsonObject n) {
  TaxelNoise noise;
  noise.tangent_sigma_m = n.Sigma("tangent_sigma_m", 0.1, "m");
  noise.normal_sigma_m = n.Sigma("normal_sigma_m", 0.1, "m");
  noise.surface_correction = n.Bool("surface_correction", true);
  if (n.Has("activation_radius_m") != n.Has("contact_offset_m")) {
    n.Fail(n.Has("activation_radius_m") ? "contact_offset_m" : "activation_radius_m",
           "the contact model needs both activation_radius_m and contact_offset_m");
  }
  if (n.Has("activation_radius_m")) {
    noise.activation_radius_m = n.Positive("activation_radius_m", 0.1, "m");
    noise.contact_offset_m = n.NumberIn("contact_offset_m", 0, *noise.activation_radius_m, "m");
  }
  n.Finish();
  return noise;
}

// The kind's own keys of the metadata, checked against `model`; returns the
// reader of its sample files.
SampleReader<SkinTouchSample> ReadSkinTouchKeys(JsonObject& meta, const RobotModel& model, SkinTouchDataset* ds) {
  ds->touched_link = meta.String("touched_link");
  ds->touching_frame = meta.String("touching_frame");
  const int touched = model.JointIndex(ds->touched_link);
  if (touched < 0) meta.Fail("touched_link", "robot '" + model.name + "' has no joint '" + ds->touched_link + "'");
  Attachment to;
  if (!model.FrameAttachment(ds->touching_frame, &to)) {
    meta.Fail("touching_frame", "robot '" + model.name + "' has no frame '" + ds->touching_frame + "'");
  }
  ds->chains = ReadChains(meta, model, touched, to);
  if (meta.Has("taxel_noise")) ds->taxel_noise = ReadTaxelNoise(meta.Object("taxel_noise"));
  if (meta.Has("encoder_sigma_rad")) ds->encoder_sigma_rad = meta.Sigma("encoder_sigma_rad", 0.1, "rad");
  const std::vector<int> variables = KinematicPath(model, model.JointAttachment(touched), to).Variables();
  return [&model, variables, touched, noise = ds->taxel_noise](const std::filesystem::path& csv) {
    return ReadSamples(csv, model, variables, touched, noise);
  };
}

nlohmann::json OwnKeys(const SkinTouchDataset& ds) {
  nlohmann::json meta = {
      {"kind", "skin_touch"}, {"touched_link", ds.touched_link}, {"touching_frame", ds.touching_frame}};
  meta.update(ds.chains);
  if (ds.taxel_noise) {
    meta["taxel_noise"] = {{"tangent_sigma_m", ds.taxel_noise->tangent_sigma_m},
                           {"normal_sigma_m", ds.taxel_noise->normal_sigma_m},
                           {"surface_correction", ds.taxel_noise->surface_correction}};
    if (ds.taxel_noise->activation_radius_m && ds.taxel_noise->contact_offset_m) {
      meta["taxel_noise"]["activation_radius_m"] = *ds.taxel_noise->activation_radius_m;
      meta["taxel_noise"]["contact_offset_m"] = *ds.taxel_noise->contact_offset_m;
    }
  }
  if (ds.encoder_sigma_rad) meta["encoder_sigma_rad"] = *ds.encoder_sigma_rad;
  return meta;
}

}  // namespace

// The taxels column holds the activated ids joined by ';'.
SampleColumns<SkinTouchSample> SkinTouchColumns() {
  return {{"taxels"}, [](const SkinTouchSample& s, std::vector<std::string>* row) {
            std::string ids;
            for (int id : s.taxels) ids += (ids.empty() ? "" : ";") + std::to_string(id);
            row->push_back(ids);
          }};
}

SkinTouchDataset LoadSkinTouchDataset(const std::filesystem::path& file, const RobotModel& model) {
  SkinTouchDataset ds = ReadDatasetFile<SkinTouchDataset>(file, "skin_touch", model, ReadSkinTouchKeys);
  // Touches whose taxels no contact of the contact model fires keep the
  // taxels' mean, without a covariance (held-out ones count not: only their
  // angles are used).
  const std::optional<TaxelNoise>& noise = ds.taxel_noise;
  if (noise && noise->activation_radius_m && noise->contact_offset_m) {
    for (const SkinTouchSample& s : ds.samples) {
      if (!s.covariance) ++ds.outside_contact_model;
    }
  }
  return ds;
}

namespace {

// Each sample's region: the patch of its first taxel, cut into kStretches
// along the patch's longest extent (the principal axis of its taxels).
std::vector<SampleRegion> SkinRegions(const RobotModel& model, const std::vector<SkinTouchSample>& samples) {
  constexpr int kStretches = 5;
  struct Axis {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero(), along = Eigen::Vector3d::UnitX();
    double lo = 0, hi = 0;
  };
  std::vector<Axis> axes(model.skin.size());
  for (size_t p = 0; p < model.skin.size(); ++p) {
    const std::vector<Taxel>& taxels = model.skin[p].taxels;
    if (taxels.empty()) continue;
    Axis& a = axes[p];
    for (const Taxel& t : taxels) a.centre += t.position / static_cast<double>(taxels.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const Taxel& t : taxels) scatter += (t.position - a.centre) * (t.position - a.centre).transpose();
    a.along = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(2);
    a.lo = a.hi = 0;
    for (const Taxel& t : taxels) {
      a.lo = std::min(a.lo, a.along.dot(t.position - a.centre));
      a.hi = std::max(a.hi, a.along.dot(t.position - a.centre));
    }
  }
  std::vector<SampleRegion> out;
  for (const SkinTouchSample& s : samples) {
    int p = -1, t = -1;
    model.FindTaxel(s.taxels.at(0), &p, &t);
    const Axis& a = axes[p];
    const double u = a.hi > a.lo ? (a.along.dot(s.p_s - a.centre) - a.lo) / (a.hi - a.lo) : 0.5;
    const int stretch = std::clamp(static_cast<int>(u * kStretches), 0, kStretches - 1);
    out.push_back({model.skin[p].name + " " + std::to_string(stretch + 1) + "/" + std::to_string(kStretches),
                   a.along,
                   s.normal});
  }
  return out;
}

Dataset LoadSkinTouch(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  auto ds = std::make_shared<const SkinTouchDataset>(LoadSkinTouchDataset(spec.path, model));
  // The skin's own noise, per sample along its normal, unless the job states
  // one sigma (or the dataset only its total, position_sigma_m).
  const bool per_sample = ds->taxel_noise && !spec.sigma_m;
  const NoiseModel noise = per_sample ? NoiseModel() : ChooseNoise(spec, ds->common, reporter);
  std::vector<PointSample> samples;
  for (const SkinTouchSample& s : ds->samples) {
    const Eigen::Matrix3d cov = s.covariance ? *s.covariance : per_sample ? TaxelCovariance(*ds->taxel_noise, s.normal)
                                                                          : Eigen::Matrix3d::Zero();
    samples.push_back({s.q, s.p_s, s.weight, per_sample ? NoiseModel::FromCovariance(cov) : noise});
  }
  if (per_sample && ds->taxel_noise->activation_radius_m) {
    reporter.Progress("dataset '" + spec.name + "': contacts from the skin's contact model (activation radius " +
                      FormatNumber(*ds->taxel_noise->activation_radius_m * 1e3, "%.3g") + " mm, contact offset " +
                      FormatNumber(*ds->taxel_noise->contact_offset_m * 1e3, "%.3g") + " mm)");
    if (ds->outside_contact_model > 0) {
      reporter.Warning("warning: " + spec.path.string() + ": " + std::to_string(ds->outside_contact_model) + " of " +
                       std::to_string(ds->samples.size()) +
                       " touches fire taxels that no contact of the skin's contact model fires (a wider activation, "
                       "two contacts): they keep the taxels' mean and the stated taxel_noise");
    }
  }
  const std::optional<double> encoder = spec.encoder_sigma_rad ? spec.encoder_sigma_rad : ds->encoder_sigma_rad;
  if (spec.joint_corrections && !encoder) {
    throw InputError(spec.path.string() +
                     ": joint_corrections need the encoder noise: encoder_sigma_rad in the dataset or in the job's "
                     "dataset entry");
  }
  const std::shared_ptr<const KinematicPath> path = SkinTouchPath(model, ds->touched_link, ds->touching_frame);
  if (per_sample && encoder) {
    // The encoders' share of each point's error, to first order at the
    // nominal model, unless the angles get corrections of their own.
    const std::vector<std::vector<double>> values = path->BlockValues(model);
    std::vector<const double*> pointers;
    for (const std::vector<double>& v : values) pointers.push_back(v.data());
    if (!spec.joint_corrections) AddEncoderNoise(*path, pointers, *encoder, &samples);
  }
  Dataset d = LoadedDataset(ds,
                            model,
                            MakeSkinTouchBuilder(model,
                                                 ds->touched_link,
                                                 ds->touching_frame,
                                                 std::move(samples),
                                                 spec.loss,
                                                 spec.joint_corrections ? *encoder : 0.0),
                            OwnKeys(*ds),
                            SkinTouchColumns());
  d.reads_encoder_noise = true;
  // The angles' noise the model carries (propagated into each point, or the
  // corrections' prior): what a redraw of these data perturbs the angles by.
  d.encoder_sigma_rad = encoder && (per_sample || spec.joint_corrections) ? *encoder : 0.0;
  d.sample_regions = SkinRegions(model, ds->samples);
  return d;
}

const bool kSkinTouchDatasetRegistered = RegisterDatasetKind("skin_touch", LoadSkinTouch);

}  // namespace

}  // namespace calib
