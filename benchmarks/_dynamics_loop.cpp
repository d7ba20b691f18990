// Benchmark-only (benchmarks/retime_floor.py --compiled): the per-configuration pinocchio calls of
// robots.site_energy (computeMinverse, then getJointJacobian in LOCAL for each parent joint), in a C++ loop
// over many configurations instead of a Python loop. Not part of the library. The model is passed as
// pinocchio's own serialisation (Model.saveToString), so any pinocchio model works.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/serialization.hpp>
#include <string>

namespace {
struct Handle {
  pinocchio::Model model;
  pinocchio::Data data;
};
}  // namespace

extern "C" {
void* vs_load(const char* text) {
  auto* h = new Handle();
  h->model.loadFromString(std::string(text));
  h->data = pinocchio::Data(h->model);
  return h;
}

void vs_free(void* p) { delete static_cast<Handle*>(p); }

// Q (n, nq) row-major; parents (np,); Minv out (n, nv, nv) row-major, symmetric;
// J out (np, n, 6, nv) row-major: the LOCAL spatial Jacobian of each parent joint.
void vs_batch(void* p, long n, const double* Q, int np, const int* parents, double* Minv, double* J) {
  auto* h = static_cast<Handle*>(p);
  const auto& m = h->model;
  auto& d = h->data;
  const int nq = m.nq, nv = m.nv;
  Eigen::VectorXd q(nq);
  Eigen::Matrix<double, 6, Eigen::Dynamic> Jj(6, nv);
  for (long k = 0; k < n; ++k) {
    q = Eigen::Map<const Eigen::VectorXd>(Q + k * nq, nq);
    pinocchio::computeMinverse(m, d, q);  // upper triangle
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) Minv[(k * nv + i) * nv + j] = i <= j ? d.Minv(i, j) : d.Minv(j, i);
    for (int s = 0; s < np; ++s) {
      Jj.setZero();
      pinocchio::getJointJacobian(m, d, parents[s], pinocchio::LOCAL, Jj);
      double* out = J + ((long)s * n + k) * 6 * nv;
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < nv; ++c) out[r * nv + c] = Jj(r, c);
    }
  }
}
}
