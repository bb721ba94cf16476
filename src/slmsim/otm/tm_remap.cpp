// Local conservative enthalpy remap of the thermo-mechanical OTM solver after an LME rebuild
// (docs/otm_mechanics.md, "Remap after a rebuild"; docs/theory.md). Units: SI.
//
// Point p owns the share m_p h_p of the nodal enthalpy, h_p = Σ_a N_a H(Θ_a) (Σ_p m_p h_p = Σ_a M_a H_a
// by Σ_a N_a = 1 and M_a = Σ_p N_a m_p). The rebuild changes N_a and hence M_a; with the nodal
// temperatures kept, h_p changes by δh_p = h_p,old − h_p,new, which is nonzero only where the
// temperature varies across the point's support. That mismatch m_p δh_p is returned to the free nodes
// of p itself, with weights N_a / Σ_free N_b: ΔE_a = Σ_p (N_a / Σ_free N_b) m_p δh_p and
// H_a ← H_a + ΔE_a / M_a. Conservation: Σ_a M_a H_a (new) = Σ_p m_p h_p,new + Σ_p m_p δh_p = Σ_p m_p
// h_p,old, exact to rounding. Locality: a point in a region of uniform temperature has δh_p = 0, so
// no heat moves there (the former uniform shift of H moved heat across the whole body). The update is
// bounded: ΔE_a / M_a is a weighted mean of the δh_p of the points around a.
#include <cmath>

#include "slmsim/otm/tm_solver.hpp"

namespace slmsim::otm {

std::vector<double> ThermoMechanicalSolver::point_enthalpies() const {
  std::vector<double> hn(d_.nodes.size());
  for (std::size_t a = 0; a < hn.size(); ++a) hn[a] = material_.enthalpy(d_.nodes.temperature[a]);
  std::vector<double> h(d_.points.size(), 0.0);
  for (std::size_t p = 0; p < d_.points.size() && p < sf_.size(); ++p) {
    if (removed_[p]) continue;
    double s = 0.0;
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k) s += sf_.values[k] * hn[sf_.nodes[k]];
    h[p] = s;
  }
  return h;
}

void ThermoMechanicalSolver::remap_enthalpy(const std::vector<double>& h_old) {
  const std::vector<double> h_new = point_enthalpies();
  const std::size_t nn = d_.nodes.size();
  std::vector<double> de(nn, 0.0);
  const auto is_free = [&](std::size_t a) { return !fixed_t_[a] && mass_[a] > 0.0; };
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    if (removed_[p]) continue;
    const double delta = d_.points.mass[p] * (h_old[p] - h_new[p]);
    if (delta == 0.0) continue;
    double wsum = 0.0;
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k)
      if (is_free(sf_.nodes[k])) wsum += sf_.values[k];
    if (!(wsum > 0.0)) {
      ledger_.dirichlet -= delta;  // only Dirichlet nodes: the reservoir takes the difference
      continue;
    }
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k)
      if (is_free(sf_.nodes[k])) de[sf_.nodes[k]] += sf_.values[k] / wsum * delta;
  }
  for (std::size_t a = 0; a < nn; ++a)
    if (de[a] != 0.0 && is_free(a))
      d_.nodes.temperature[a] =
          material_.temperature_from_enthalpy(material_.enthalpy(d_.nodes.temperature[a]) + de[a] / mass_[a]);
}

}  // namespace slmsim::otm
