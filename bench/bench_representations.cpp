// Conversions and composition, each beside its plain-Eigen neighbour.
// Names pair as BM_rotkit_<op> / BM_eigen_<op>; inputs are pre-generated and
// cycled; counter max_err_rad is the worst error over the input set against a
// long-double reference (so a faster neighbour cannot hide being less exact).

#include <benchmark/benchmark.h>

#include <rotkit/constants.hpp>
#include <rotkit/rotkit.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "synthetic/draws.hpp"

namespace {

using LD = long double;
constexpr std::size_t kInputs = 1024;
constexpr std::size_t kMask = kInputs - 1;

struct Inputs {
  std::vector<rotkit::Rotationd> rotations;
  std::vector<Eigen::Quaterniond> quaternions;
  std::vector<Eigen::Matrix3d> matrices;
  std::vector<Eigen::Vector3d> axes, rotation_vectors, vectors, euler_xyz;
  std::vector<double> angles;
  std::vector<Eigen::Matrix<LD, 4, 1>> reference;  // (w, x, y, z)
};

// Random rotations, one in eight near 0 or near π (where formulas break).
const Inputs& inputs() {
  static const Inputs in = [] {
    Inputs d;
    std::mt19937_64 rng(42);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> u(0, 1);
    for (std::size_t n = 0; n < kInputs; ++n) {
      Eigen::Matrix<LD, 3, 1> axis = rotkit_synthetic::draw<3, LD>(g, rng);
      axis.normalize();
      LD angle = rotkit::pi<long double>() * LD(u(rng));
      if (n % 8 == 0) angle = std::pow(10.0L, -LD(1 + n % 15));
      if (n % 8 == 4) angle = rotkit::pi<long double>() - std::pow(10.0L, -LD(1 + n % 15));
      Eigen::Matrix<LD, 4, 1> q;
      q << std::cos(angle / 2), std::sin(angle / 2) * axis;
      d.reference.push_back(q);
      const Eigen::Quaterniond qd(double(q(0)), double(q(1)), double(q(2)), double(q(3)));
      d.quaternions.push_back(qd);
      d.rotations.push_back(rotkit::Rotationd::from_quaternion(qd));
      d.matrices.push_back(qd.toRotationMatrix());
      d.axes.push_back(axis.cast<double>());
      d.angles.push_back(double(angle));
      d.rotation_vectors.push_back((axis * angle).cast<double>());
      d.vectors.push_back(rotkit_synthetic::draw<3>(g, rng));
      d.euler_xyz.push_back((rotkit_synthetic::draw<3>(u, rng) - Eigen::Vector3d::Constant(0.5)).cwiseProduct(Eigen::Vector3d(3, 1.5, 3)));
    }
    return d;
  }();
  return in;
}

LD angle_to_reference(const Eigen::Quaterniond& q, const Eigen::Matrix<LD, 4, 1>& ref) {
  const Eigen::Matrix<LD, 4, 1> p(LD(q.w()), LD(q.x()), LD(q.y()), LD(q.z()));
  const Eigen::Matrix<LD, 4, 1> pn = p.normalized();
  const LD w = pn.dot(ref);
  const Eigen::Matrix<LD, 3, 1> v =
      pn(0) * ref.tail<3>() - ref(0) * pn.tail<3>() - pn.tail<3>().cross(ref.tail<3>());
  return 2 * std::atan2(v.norm(), std::fabs(w));
}

template <typename F>
double max_quaternion_error(F&& convert) {
  const Inputs& in = inputs();
  LD worst = 0;
  for (std::size_t n = 0; n < kInputs; ++n) worst = std::max(worst, angle_to_reference(convert(n), in.reference[n]));
  return double(worst);
}

double max_matrix_error(const std::vector<Eigen::Matrix3d>& got) {
  const Inputs& in = inputs();
  LD worst = 0;
  for (std::size_t n = 0; n < kInputs; ++n) {
    const auto& q = in.reference[n];
    const LD w = q(0);
    const Eigen::Matrix<LD, 3, 1> v = q.tail<3>();
    Eigen::Matrix<LD, 3, 3> s;
    s << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
    const Eigen::Matrix<LD, 3, 3> r =
        (w * w - v.dot(v)) * Eigen::Matrix<LD, 3, 3>::Identity() + 2 * v * v.transpose() + 2 * w * s;
    worst = std::max(worst, (got[n].cast<LD>() - r).norm());
  }
  return double(worst);
}

// --- quaternion -> matrix --------------------------------------------------
void BM_rotkit_to_matrix(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[i++ & kMask].as_matrix());
  std::vector<Eigen::Matrix3d> got;
  for (const auto& r : in.rotations) got.push_back(r.as_matrix());
  state.counters["max_err"] = max_matrix_error(got);
}
void BM_eigen_to_matrix(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.quaternions[i++ & kMask].toRotationMatrix());
  std::vector<Eigen::Matrix3d> got;
  for (const auto& q : in.quaternions) got.push_back(q.toRotationMatrix());
  state.counters["max_err"] = max_matrix_error(got);
}

// --- matrix -> quaternion --------------------------------------------------
void BM_rotkit_from_matrix(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rotkit::Rotationd::from_matrix(in.matrices[i++ & kMask]));
  state.counters["max_err_rad"] =
      max_quaternion_error([&](std::size_t n) { return rotkit::Rotationd::from_matrix(in.matrices[n]).quaternion(); });
}
void BM_eigen_from_matrix(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(Eigen::Quaterniond(in.matrices[i++ & kMask]));
  state.counters["max_err_rad"] = max_quaternion_error([&](std::size_t n) { return Eigen::Quaterniond(in.matrices[n]); });
}
void BM_rotkit_from_matrix_unchecked(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rotkit::Rotationd::from_matrix_unchecked(in.matrices[i++ & kMask]));
  state.counters["max_err_rad"] = max_quaternion_error(
      [&](std::size_t n) { return rotkit::Rotationd::from_matrix_unchecked(in.matrices[n]).quaternion(); });
}
// The same Eigen code, named so that the unchecked variant has its pair.
void BM_eigen_from_matrix_unchecked(benchmark::State& state) { BM_eigen_from_matrix(state); }

// --- axis-angle -------------------------------------------------------------
void BM_rotkit_from_axis_angle(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++ & kMask;
    benchmark::DoNotOptimize(rotkit::Rotationd::from_axis_angle(in.axes[n], in.angles[n]));
  }
  state.counters["max_err_rad"] = max_quaternion_error(
      [&](std::size_t n) { return rotkit::Rotationd::from_axis_angle(in.axes[n], in.angles[n]).quaternion(); });
}
void BM_eigen_from_axis_angle(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++ & kMask;
    benchmark::DoNotOptimize(Eigen::Quaterniond(Eigen::AngleAxisd(in.angles[n], in.axes[n])));
  }
  state.counters["max_err_rad"] = max_quaternion_error(
      [&](std::size_t n) { return Eigen::Quaterniond(Eigen::AngleAxisd(in.angles[n], in.axes[n])); });
}
void BM_rotkit_to_axis_angle(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[i++ & kMask].as_axis_angle());
  state.counters["max_err_rad"] = max_quaternion_error([&](std::size_t n) {
    const auto aa = in.rotations[n].as_axis_angle();
    return Eigen::Quaterniond(Eigen::AngleAxisd(aa.angle, aa.axis));
  });
}
void BM_eigen_to_axis_angle(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(Eigen::AngleAxisd(in.quaternions[i++ & kMask]));
  state.counters["max_err_rad"] =
      max_quaternion_error([&](std::size_t n) { return Eigen::Quaterniond(Eigen::AngleAxisd(in.quaternions[n])); });
}

// --- rotation vector (Eigen's neighbour goes through AngleAxis) ------------
void BM_rotkit_from_rotation_vector(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rotkit::Rotationd::from_rotation_vector(in.rotation_vectors[i++ & kMask]));
  state.counters["max_err_rad"] = max_quaternion_error(
      [&](std::size_t n) { return rotkit::Rotationd::from_rotation_vector(in.rotation_vectors[n]).quaternion(); });
}
Eigen::Quaterniond eigen_from_rotation_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, angle > 0 ? Eigen::Vector3d(v / angle) : Eigen::Vector3d::UnitX()));
}
void BM_eigen_from_rotation_vector(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(eigen_from_rotation_vector(in.rotation_vectors[i++ & kMask]));
  state.counters["max_err_rad"] =
      max_quaternion_error([&](std::size_t n) { return eigen_from_rotation_vector(in.rotation_vectors[n]); });
}
void BM_rotkit_to_rotation_vector(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[i++ & kMask].as_rotation_vector());
  state.counters["max_err_rad"] = max_quaternion_error(
      [&](std::size_t n) { return eigen_from_rotation_vector(in.rotations[n].as_rotation_vector()); });
}
void BM_eigen_to_rotation_vector(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::AngleAxisd aa(in.quaternions[i++ & kMask]);
    benchmark::DoNotOptimize(Eigen::Vector3d(aa.angle() * aa.axis()));
  }
  state.counters["max_err_rad"] = max_quaternion_error([&](std::size_t n) {
    const Eigen::AngleAxisd aa(in.quaternions[n]);
    return eigen_from_rotation_vector(aa.angle() * aa.axis());
  });
}

// --- composition, action, inverse -------------------------------------------
void BM_rotkit_compose(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(in.rotations[n & kMask] * in.rotations[(n + 1) & kMask]);
  }
}
void BM_eigen_compose(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(Eigen::Quaterniond(in.quaternions[n & kMask] * in.quaternions[(n + 1) & kMask]));
  }
}
void BM_rotkit_rotate(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++ & kMask;
    benchmark::DoNotOptimize(Eigen::Vector3d(in.rotations[n] * in.vectors[n]));
  }
}
void BM_eigen_rotate(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++ & kMask;
    benchmark::DoNotOptimize(Eigen::Vector3d(in.quaternions[n] * in.vectors[n]));
  }
}
void BM_rotkit_inverse(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[i++ & kMask].inverse());
}
void BM_eigen_inverse(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.quaternions[i++ & kMask].conjugate());
}

// --- Euler angles (xyz extrinsic = R_z R_y R_x; Eigen's eulerAngles(2,1,0)) -
void BM_rotkit_from_euler(benchmark::State& state) {
  const auto& in = inputs();
  const auto seq = rotkit::EulerSequence::parse("xyz");
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rotkit::Rotationd::from_euler(seq, in.euler_xyz[i++ & kMask]));
}
void BM_eigen_from_euler(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d& e = in.euler_xyz[i++ & kMask];
    benchmark::DoNotOptimize(Eigen::Quaterniond(Eigen::AngleAxisd(e(2), Eigen::Vector3d::UnitZ()) *
                                                Eigen::AngleAxisd(e(1), Eigen::Vector3d::UnitY()) *
                                                Eigen::AngleAxisd(e(0), Eigen::Vector3d::UnitX())));
  }
}
// Error of extrinsic xyz angles (a, b, c), R = R_z(c) R_y(b) R_x(a), rebuilt in
// long double, against the reference: measures the conversion alone.
double max_euler_xyz_error(const std::vector<Eigen::Vector3d>& angles) {
  const Inputs& in = inputs();
  LD worst = 0;
  for (std::size_t n = 0; n < kInputs; ++n) {
    auto elementary = [](int axis, LD t) {
      Eigen::Matrix<LD, 4, 1> q(std::cos(t / 2), 0, 0, 0);
      q(1 + axis) = std::sin(t / 2);
      return q;
    };
    auto mul = [](const Eigen::Matrix<LD, 4, 1>& p, const Eigen::Matrix<LD, 4, 1>& q) {
      Eigen::Matrix<LD, 4, 1> r;
      r(0) = p(0) * q(0) - p.tail<3>().dot(q.tail<3>());
      r.tail<3>() = p(0) * q.tail<3>() + q(0) * p.tail<3>() + p.tail<3>().cross(q.tail<3>());
      return r;
    };
    const Eigen::Vector3d& e = angles[n];
    const Eigen::Matrix<LD, 4, 1> q = mul(mul(elementary(2, e(2)), elementary(1, e(1))), elementary(0, e(0)));
    const LD w = q.dot(in.reference[n]);
    const Eigen::Matrix<LD, 3, 1> v = q(0) * in.reference[n].tail<3>() - in.reference[n](0) * q.tail<3>() -
                                      q.tail<3>().cross(in.reference[n].tail<3>());
    worst = std::max(worst, 2 * std::atan2(v.norm(), std::fabs(w)));
  }
  return double(worst);
}

void BM_rotkit_to_euler(benchmark::State& state) {
  const auto& in = inputs();
  const auto seq = rotkit::EulerSequence::parse("xyz");
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[i++ & kMask].as_euler(seq));
  std::vector<Eigen::Vector3d> got;
  for (const auto& r : in.rotations) got.push_back(r.as_euler(seq));
  state.counters["max_err_rad"] = max_euler_xyz_error(got);
}
void BM_eigen_to_euler(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  // Eigen's eulerAngles(2, 1, 0) gives (c, b, a) with R = R_z(c) R_y(b) R_x(a).
  for (auto _ : state) benchmark::DoNotOptimize(Eigen::Vector3d(in.matrices[i++ & kMask].eulerAngles(2, 1, 0)));
  std::vector<Eigen::Vector3d> got;
  for (const auto& m : in.matrices) got.push_back(m.eulerAngles(2, 1, 0).reverse());
  state.counters["max_err_rad"] = max_euler_xyz_error(got);
}

// --- representations without an Eigen neighbour ----------------------------
void BM_rotkit_to_rodrigues(benchmark::State& state) {
  const auto& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(in.rotations[(i++ & kMask) | 1].as_rodrigues());
}
void BM_rotkit_from_rodrigues(benchmark::State& state) {
  const auto& in = inputs();
  std::vector<Eigen::Vector3d> m;
  for (const auto& r : in.rotations) m.push_back(r.as_rodrigues());
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(rotkit::Rotationd::from_rodrigues(m[i++ & kMask]));
}
void BM_rotkit_compose_rodrigues(benchmark::State& state) {
  const auto& in = inputs();
  std::vector<Eigen::Vector3d> m;
  for (const auto& r : in.rotations) m.push_back(r.angle() < 2.5 ? r.as_rodrigues() : Eigen::Vector3d(0.1, 0.2, 0.3));
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(rotkit::compose_rodrigues<double>(m[n & kMask], m[(n + 7) & kMask]));
  }
}
void BM_rotkit_compose_cayley(benchmark::State& state) {
  const auto& in = inputs();
  std::vector<Eigen::Vector3d> u;
  for (const auto& r : in.rotations) u.push_back(r.angle() < 2.5 ? r.as_cayley() : Eigen::Vector3d(0.1, 0.2, 0.3));
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t n = i++;
    benchmark::DoNotOptimize(rotkit::compose_cayley<double>(u[n & kMask], u[(n + 7) & kMask]));
  }
}

}  // namespace

BENCHMARK(BM_rotkit_to_matrix);
BENCHMARK(BM_eigen_to_matrix);
BENCHMARK(BM_rotkit_from_matrix);
BENCHMARK(BM_eigen_from_matrix);
BENCHMARK(BM_rotkit_from_matrix_unchecked);
BENCHMARK(BM_eigen_from_matrix_unchecked);
BENCHMARK(BM_rotkit_from_axis_angle);
BENCHMARK(BM_eigen_from_axis_angle);
BENCHMARK(BM_rotkit_to_axis_angle);
BENCHMARK(BM_eigen_to_axis_angle);
BENCHMARK(BM_rotkit_from_rotation_vector);
BENCHMARK(BM_eigen_from_rotation_vector);
BENCHMARK(BM_rotkit_to_rotation_vector);
BENCHMARK(BM_eigen_to_rotation_vector);
BENCHMARK(BM_rotkit_compose);
BENCHMARK(BM_eigen_compose);
BENCHMARK(BM_rotkit_rotate);
BENCHMARK(BM_eigen_rotate);
BENCHMARK(BM_rotkit_inverse);
BENCHMARK(BM_eigen_inverse);
BENCHMARK(BM_rotkit_from_euler);
BENCHMARK(BM_eigen_from_euler);
BENCHMARK(BM_rotkit_to_euler);
BENCHMARK(BM_eigen_to_euler);
BENCHMARK(BM_rotkit_to_rodrigues);
BENCHMARK(BM_rotkit_from_rodrigues);
BENCHMARK(BM_rotkit_compose_rodrigues);
BENCHMARK(BM_rotkit_compose_cayley);

BENCHMARK_MAIN();
