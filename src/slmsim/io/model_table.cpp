#include "slmsim/io/model_table.hpp"

#include <algorithm>

#include "slmsim/dem/contact_keys.hpp"

namespace slmsim::io {

namespace {
const std::vector<std::string> kPB{"powder_bed"}, kLD{"laser_dem"}, kAB{"absorptivity"}, kOT{"otm_thermal"},
    kOD{"otm_droplet"}, kOF{"otm_fusion", "track"}, kDEM{"powder_bed", "laser_dem", "spreading"},
    kSP{"spreading"}, kMat{"powder_bed",  "laser_dem",   "otm_thermal", "otm_fusion",
                           "otm_droplet", "plate_track", "track",       "spreading"},
    kHeat{"laser_dem", "otm_thermal", "otm_fusion", "track"},
    kBeam{"absorptivity", "laser_dem", "otm_thermal", "otm_fusion", "track"},
    kOTF{"otm_thermal", "otm_fusion", "track"}, kMech{"otm_fusion", "otm_droplet", "track"};
}  // namespace

const std::vector<ModelKeyword>& model_keywords() {
  // One row per keyword: part, key, value, the kinds that read it, what it selects. The [contact]
  // keywords come from the parts' declarations (dem/contact_keys.hpp), after the normal law's row.
  static const std::vector<ModelKeyword> table = [] {
    // clang-format off
  std::vector<ModelKeyword> rows = {
      {"source",        "source",                         "rays",                         kHeat,    "ray tracer: ray sets, reduced speed (eq. 11), reflection on spheres (eq. 42-48)"},
      {"source",        "source",                         "volumetric",                   kHeat,    "Gaussian Beer-Lambert volume source (eq. 5-9), volume correction (eq. 10)"},
      {"beam",          "beam.profile",                   "gaussian",                     kBeam,    "Gaussian intensity profile of radius R (eq. 9)"},
      {"beam",          "beam.profile",                   "top_hat",                      kBeam,    "uniform intensity over the disc of radius R"},
      {"rays",          "rays.energy_mode",               "weighted",                     kHeat,    "uniform ray positions, energy weighted by the profile"},
      {"rays",          "rays.energy_mode",               "sampled",                      kHeat,    "ray positions sampled from the profile, equal energies"},
      {"rays",          "rays.energy_mode",               "uniform_positions_weighted",   kAB,      "uniform ray positions, energy weighted by the profile"},
      {"rays",          "rays.energy_mode",               "sampled_positions_equal",      kAB,      "ray positions sampled from the profile, equal energies"},
      {"reflectance",   "rays.reflectance",               "zohdi",                        kBeam,    "Zohdi's R(theta; n, mu) (eq. 48, docs/reference.md §1.1)"},
      {"reflectance",   "rays.reflectance",               "static",                       kBeam,    "constant reflectance R (or absorptivity 1 - R)"},
      {"reflectance",   "rays.reflectance",               "fresnel",                      kBeam,    "Fresnel with a complex refractive index n + i kappa"},
      {"rays",          "rays.detection_scaling",         "none",                         kOTF,     "every point detects rays within r_det"},
      {"rays",          "rays.detection_scaling",         "volume",                       kOTF,     "r_det scaled by (V_p/h^3)^(1/3): sliver points catch fewer rays"},
      {"rays",          "rays.surface",                   "detection",                    kOTF,     "rays hit the detection spheres of the points (thesis eq. 55)"},
      {"rays",          "rays.surface",                   "indicator",                    kOTF,     "surface points from the LME indicator reflect at their normal plane (§5, Fig. 17)"},
      {"conduction",    "thermal.law",                    "thesis",                       kLD,      "Q = A k (T_j - T_i)/d, A the intersection circle (eq. 38-40)"},
      {"conduction",    "thermal.law",                    "batchelor_obrien",             kLD,      "H = 4 a k_i k_j/(k_i + k_j) (constriction resistance)"},
      {"conduction",    "thermal.law",                    "liggghts",                     kLD,      "H = 4 k_i k_j/(k_i + k_j) sqrt(A)"},
      {"conduction",    "thermal.contact_radius",         "intersection",                 kLD,      "contact radius from the intersection circle of the spheres"},
      {"conduction",    "thermal.contact_radius",         "hertz",                        kLD,      "Hertz contact radius a = sqrt(R* d)"},
      {"conduction",    "thermal.contact_conductivity",   "particle_temperatures",        kLD,      "k_i, k_j at each particle's temperature"},
      {"conduction",    "thermal.contact_conductivity",   "mean_temperature",             kLD,      "one k at the mean temperature of the pair"},
      {"conduction",    "thermal.gas",                    "none",                         kLD,      "no gas-phase conduction (thesis)"},
      {"conduction",    "thermal.gas",                    "argon",                        kLD,      "fluid-lens gas conduction with a temperature jump, argon"},
      {"conduction",    "thermal.gas",                    "nitrogen",                     kLD,      "fluid-lens gas conduction with a temperature jump, nitrogen"},
      {"thermal",       "thermal.integrator",             "trapezoidal",                  kLD,      "iterative trapezoidal rule on the enthalpy (eq. 41, typo corrected)"},
      {"thermal",       "thermal.integrator",             "explicit_euler",               kLD,      "first-order explicit update"},
      {"mode",          "mode",                           "thermal",                      kLD,      "fixed particle positions (thesis demonstration)"},
      {"mode",          "mode",                           "thermo_mechanical",            kLD,      "staggered DEM each step, E(T) softens hot particles"},
      {"normal",        "(always)",                       "hertz",                        kDEM,     "F = 4/3 E* sqrt(R*) d^1.5 (eq. 20-21)"},
      {"walls",         "container.walls",                "planes",                       kPB,      "analytic planar walls of an open box (fast default)"},
      {"walls",         "container.walls",                "particles",                    kPB,      "static wall particles, as in the thesis (§3.2)"},
      {"powder",        "powder.source",                  "generate",                     kPB,      "radii from powder.distribution on a jittered lattice"},
      {"powder",        "powder.source",                  "file",                         kPB,      "the particles of powder.file (a particles.csv of an earlier run)"},
      {"radii",         "powder.distribution",            "uniform",                      kPB,      "uniform in [r_min, r_max] (thesis)"},
      {"radii",         "powder.distribution",            "normal",                       kPB,      "truncated normal (mean, sigma)"},
      {"radii",         "powder.distribution",            "lognormal",                    kPB,      "truncated log-normal (mean, sigma) or from d10/d50/d90"},
      {"blade",         "blade.shape",                    "flat",                         kSP,      "recoater blade with a flat (square) bottom edge"},
      {"blade",         "blade.shape",                    "chamfer",                      kSP,      "recoater blade, front bottom edge chamfered at 45 degrees"},
      {"blade",         "blade.shape",                    "roller",                       kSP,      "roller (cylinder along y) with a prescribed spin"},
      {"radii",         "powder.distribution",            "lognormal",                    kSP,      "log-normal from the D10/D50/D90 diameters"},
      {"radii",         "powder.distribution",            "uniform",                      kSP,      "uniform in [r_min, r_max]"},
      {"material",      "material.preset",                "iron",                         kMat,     "pure Fe, tables of c_p(T), k(T), E(T); latent heats (docs/materials.md §1)"},
      {"material",      "material.preset",                "316L",                         kMat,     "AISI 316L after Kim 1975 / Pichler 2022 (docs/materials.md §3)"},
      {"material",      "material.preset",                "IN625",                        kMat,     "Inconel 625 after the Special Metals data sheet and Mills 2002 (docs/materials.md §9)"},
      {"otm_solver",    "solver.scheme",                  "backward_euler",               kOT,      "implicit Euler in time"},
      {"otm_solver",    "solver.scheme",                  "crank_nicolson",               kOT,      "trapezoidal rule in time (second order)"},
      {"otm_solver",    "solver.capacity",                "lumped",                       kOT,      "row-sum (lumped) heat capacity"},
      {"otm_solver",    "solver.capacity",                "consistent",                   kOT,      "consistent capacity matrix (needs body.points_per_edge >= 2)"},
      {"otm_solver",    "solver.linear_solver",           "matrix_free",                  kOT,      "matrix-free conjugate gradients"},
      {"otm_solver",    "solver.linear_solver",           "direct",                       kOT,      "sparse direct factorisation"},
      {"otm_solver",    "solver.linear_solver",           "cg_diagonal",                  kOT,      "assembled CG with a diagonal preconditioner"},
      {"otm_solver",    "solver.linear_solver",           "cg_incomplete_cholesky",       kOT,      "assembled CG with an incomplete Cholesky preconditioner"},
      {"otm_newton",    "newton.linear_solver",           "sparse_lu",                    kOF,      "sparse LU (Eigen, COLAMD) of the Newton system"},
      {"otm_newton",    "newton.linear_solver",           "bicgstab_ilut",                kOF,      "BiCGSTAB with an ILUT preconditioner"},
      {"otm_mechanics", "mechanics.reseed",               "off",                          kMech,    "no node re-seeding (otm_mechanics.md, \"Re-seeding the nodes\")"},
      {"otm_mechanics", "mechanics.reseed",               "on_failure",                   kMech,    "re-seed when a point has left the hull of its nodes"},
      {"otm_mechanics", "mechanics.reseed",               "every_step",                   kMech,    "re-seed at every rebuild"},
      {"otm_mechanics", "mechanics.mass",                 "lumped",                       kOD,      "lumped nodal mass"},
      {"otm_mechanics", "mechanics.mass",                 "consistent",                   kOD,      "consistent mass matrix"},
      {"otm_mechanics", "mechanics.mass",                 "affine",                       kOD,      "consistent plus the hourglass matrix of the stabilisation (otm_mechanics.md)"},
      {"drop",          "drop.shape",                     "sphere",                       kOD,      "one spherical drop"},
      {"drop",          "drop.shape",                     "cube",                         kOD,      "one cube of liquid"},
      {"drop",          "drop.shape",                     "two_spheres",                  kOD,      "two touching drops (coalescence)"},
      {"integrator",    "(always)",                       "gear5",                        kDEM,     "5-value Gear predictor-corrector, c = (19/90, 3/4, 1, 1/2, 1/12) (eq. 12-14, 31-34)"},
  };
    // clang-format on
    const auto normal =
        std::find_if(rows.begin(), rows.end(), [](const ModelKeyword& m) { return m.part == "normal"; });
    std::vector<ModelKeyword> contact;
    for (const auto& k : dem::contact_keys())
      for (const auto& w : k.keywords) contact.push_back({k.part, "contact." + k.key, w.name, kDEM, w.doc});
    rows.insert(normal + 1, contact.begin(), contact.end());
    return rows;
  }();
  return table;
}

std::vector<std::string> accepted_keywords(const std::string& key, const std::string& kind) {
  std::vector<std::string> out;
  for (const auto& m : model_keywords()) {
    if (m.key != key) continue;
    if (!m.kinds.empty() && std::find(m.kinds.begin(), m.kinds.end(), kind) == m.kinds.end()) continue;
    if (std::find(out.begin(), out.end(), m.keyword) == out.end()) out.push_back(m.keyword);
  }
  return out;
}

}  // namespace slmsim::io
