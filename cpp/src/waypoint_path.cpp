/// @file waypoint_path.cpp
/// WaypointPath (path.hpp): the interpolating spline, its arc-length parameterization and
/// the closest-point search on it.
///
/// The spline. Knots theta_0 = 0, theta_{i+1} = theta_i + |P_{i+1} - P_i| (chord length).
/// Degree p = 2m + 1. On span i (length h_i, u = (theta - theta_i) / h_i in [0, 1]) the
/// polynomial is the Hermite interpolant of the value and derivatives 1..m at both ends:
/// with the scaled data alpha_j = h^j X^(j)(theta_i), beta_j = h^j X^(j)(theta_{i+1}),
///     Q(u) = sum_j q_j u^j,  q = G [alpha; beta],
/// G the constant (p + 1) x (2m + 2) matrix of the degree (q_j = alpha_j / j! for j <= m;
/// q_{m+1..p} from Q^(k)(1) = beta_k, k = 0..m). The unknowns are the derivatives 1..m at
/// the knots; the equations are the continuity of the derivatives m+1 .. 2m at every
/// interior knot (closed: every knot), so X is C^(2m) = C^(p-1). Open ends supply m known
/// derivatives each (the unit end chord, then zeros). The system is block tridiagonal
/// (periodic when closed); SparseLU solves it for x and y at once.
///
/// Arc length. Each span is cut into K >= 4 equal pieces, K doubled until the 16-point
/// Gauss-Legendre rule's lengths of the span with K and 2K pieces agree to 1e-14
/// relative; the cumulative arc length at the piece ends is stored. s(theta) is the
/// value at the piece's start plus the same rule over [piece start, theta]; theta(s) is
/// the safeguarded Newton iteration (bisection whenever a step leaves the bracket) on
/// s(theta) - s = 0 in the piece that holds s.
#include <auvtrack/errors.hpp>
#include <auvtrack/path.hpp>

#include "curve_search.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace auvtrack {
namespace detail {

class WaypointSpline {
 public:
  static constexpr int kMaxDegree = 15;

  WaypointSpline(const std::vector<Eigen::Vector2d>& pts, bool closed, int degree);

  bool closed() const { return closed_; }
  double theta_end() const { return knots_.back(); }
  double length() const { return length_; }
  double max_curvature() const { return max_curvature_; }
  const std::vector<double>& knot_arcs() const { return knot_s_; }
  const std::vector<double>& sample_thetas() const { return samples_; }

  /// The span holding theta in [0, theta_end()].
  int span_of(double theta) const {
    const auto it = std::upper_bound(knots_.begin(), knots_.end(), theta);
    return std::clamp(int(it - knots_.begin()) - 1, 0, int(h_.size()) - 1);
  }
  double span_length(int span) const { return h_[span]; }

  /// d[k] = X^(k)(theta) for k = 0..order (order <= 3), theta in span `span`.
  void eval(int span, double theta, Eigen::Vector2d* d, int order) const {
    const double h = h_[span], u = (theta - knots_[span]) / h;
    const double* c = &coef_[std::size_t(span) * 2 * (p_ + 1)];
    for (int axis = 0; axis < 2; ++axis, c += p_ + 1) {
      // Horner for the Taylor coefficients of Q at u.
      double q0 = c[p_], q1 = 0, q2 = 0, q3 = 0;
      for (int j = p_ - 1; j >= 0; --j) {
        q3 = q3 * u + q2;
        q2 = q2 * u + q1;
        q1 = q1 * u + q0;
        q0 = q0 * u + c[j];
      }
      const double q[4] = {q0, q1 / h, 2 * q2 / (h * h), 6 * q3 / (h * h * h)};
      for (int k = 0; k <= order; ++k) d[k][axis] = q[k];
    }
  }
  /// |X'(theta)| in span `span` (the quadratures' integrand: Horner on X' alone).
  double speed(int span, double theta) const {
    const double u = (theta - knots_[span]) * inv_h_[span];
    const double* c = &dcoef_[std::size_t(span) * 2 * p_];
    double dx = c[p_ - 1], dy = c[2 * p_ - 1];
    for (int j = p_ - 2; j >= 0; --j) {
      dx = dx * u + c[j];
      dy = dy * u + c[p_ + j];
    }
    return std::sqrt(dx * dx + dy * dy);
  }
  /// s(theta) for theta in [0, theta_end()].
  double arc(double theta) const {
    const auto it = std::upper_bound(sub_theta_.begin(), sub_theta_.end(), theta);
    const int j = std::clamp(int(it - sub_theta_.begin()) - 1, 0, int(sub_span_.size()) - 1);
    return sub_s_[j] + piece_arc(j, theta);
  }
  /// theta(s) for s in [0, length()] (clamped), and its span. Start: the cubic Hermite
  /// interpolant of theta(s) on the piece (slopes dtheta/ds = 1 / |X'| at its ends, error
  /// O(piece^4)); then Newton, bracketed by the piece. Newton's error after a step of size
  /// d is ~ d^2 |X'|' / (2 |X'|), so a step below 1e-9 of the piece leaves rounding only.
  double theta_of(double s, int& span) const {
    const auto it = std::upper_bound(sub_s_.begin(), sub_s_.end(), s);
    const int j = std::clamp(int(it - sub_s_.begin()) - 1, 0, int(sub_span_.size()) - 1);
    span = sub_span_[j];
    double a = sub_theta_[j], b = sub_theta_[j + 1];
    const double width = b - a, s0 = sub_s_[j], ds = sub_s_[j + 1] - s0;
    s = std::clamp(s, s0, sub_s_[j + 1]);
    const double u = (s - s0) / ds, v = 1.0 - u;
    double th = (1 + 2 * u) * v * v * a + u * v * v * ds / sub_g_[j] + u * u * (3 - 2 * u) * b -
                u * u * v * ds / sub_g_[j + 1];
    th = std::clamp(th, a, b);
    const double tol =
        1e-9 * width + 4 * std::numeric_limits<double>::epsilon() * (std::abs(s) + b);
    for (int iteration = 0; iteration < 100; ++iteration) {
      const double f = s0 + piece_arc(j, th) - s;
      if (f > 0)
        b = th;
      else
        a = th;
      const double step = f / speed(span, th);
      const double next = th - step;
      if (!(next >= a && next <= b)) {
        th = 0.5 * (a + b);
        continue;
      }
      th = next;
      if (std::abs(step) <= tol) break;
    }
    return th;
  }
  /// Signed curvature (X' x X'') / |X'|^3 at theta in span.
  double curvature(int span, double theta) const {
    Eigen::Vector2d d[3];
    eval(span, theta, d, 2);
    const double g = d[1].norm();
    return (d[1][0] * d[2][1] - d[1][1] * d[2][0]) / (g * g * g);
  }

 private:
  double piece_arc(int j, double theta) const {
    const int span = sub_span_[j];
    return integrate16([&](double th) { return speed(span, th); }, sub_theta_[j], theta);
  }
  void solve_derivatives(const std::vector<Eigen::Vector2d>& pts,
                         std::vector<std::vector<Eigen::Vector2d>>& D) const;
  void build_arc_table();
  void find_max_curvature();

  bool closed_;
  int p_, m_;
  std::vector<double> knots_, h_;
  std::vector<double> coef_;   // span i: q_0..q_p of x, then of y
  std::vector<double> dcoef_;  // span i: the coefficients of X' in u (x, then y), p each
  std::vector<double> inv_h_;
  std::vector<double> sub_theta_, sub_s_, sub_g_;  // piece ends: theta, s, |X'|
  std::vector<int> sub_span_;
  std::vector<double> knot_s_, samples_;
  double length_ = 0, max_curvature_ = 0;
};

namespace {
double factorial(int n) {
  double f = 1;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

/// G of degree 2m + 1: q = G [alpha; beta] (see the file comment).
Eigen::MatrixXd hermite_matrix(int m) {
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2 * m + 2, 2 * m + 2);
  for (int j = 0; j <= m; ++j) G(j, j) = 1.0 / factorial(j);
  Eigen::MatrixXd M(m + 1, m + 1), B = Eigen::MatrixXd::Zero(m + 1, 2 * m + 2);
  for (int k = 0; k <= m; ++k) {
    for (int jj = 0; jj <= m; ++jj) M(k, jj) = factorial(m + 1 + jj) / factorial(m + 1 + jj - k);
    for (int j = k; j <= m; ++j) B(k, j) = -1.0 / factorial(j - k);
    B(k, m + 1 + k) = 1.0;
  }
  G.bottomRows(m + 1) = M.fullPivLu().solve(B);
  return G;
}
}  // namespace

WaypointSpline::WaypointSpline(const std::vector<Eigen::Vector2d>& pts, bool closed, int degree)
    : closed_(closed), p_(degree), m_((degree - 1) / 2) {
  const int N = int(pts.size()), n = closed ? N : N - 1;
  knots_.assign(std::size_t(n) + 1, 0.0);
  h_.resize(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    h_[i] = (pts[(i + 1) % N] - pts[i]).norm();
    knots_[i + 1] = knots_[i] + h_[i];
  }
  std::vector<std::vector<Eigen::Vector2d>> D;  // D[knot][j], j = 0..m
  solve_derivatives(pts, D);

  const int m = m_, p = p_;
  const Eigen::MatrixXd G = hermite_matrix(m);
  coef_.assign(std::size_t(n) * 2 * (p + 1), 0.0);
  for (int i = 0; i < n; ++i) {
    const int left = i, right = (i + 1) % N;
    Eigen::Matrix<double, Eigen::Dynamic, 2> gamma(2 * m + 2, 2);
    double hj = 1.0;
    for (int j = 0; j <= m; ++j, hj *= h_[i]) {
      gamma.row(j) = hj * D[left][j].transpose();
      gamma.row(m + 1 + j) = hj * D[right][j].transpose();
    }
    const Eigen::Matrix<double, Eigen::Dynamic, 2> q = G * gamma;
    double* c = &coef_[std::size_t(i) * 2 * (p + 1)];
    for (int j = 0; j <= p; ++j) {
      c[j] = q(j, 0);
      c[p + 1 + j] = q(j, 1);
    }
  }
  inv_h_.resize(std::size_t(n));
  dcoef_.assign(std::size_t(n) * 2 * p, 0.0);
  for (int i = 0; i < n; ++i) {
    inv_h_[i] = 1.0 / h_[i];
    const double* c = &coef_[std::size_t(i) * 2 * (p + 1)];
    double* dc = &dcoef_[std::size_t(i) * 2 * p];
    for (int j = 1; j <= p; ++j) {
      dc[j - 1] = j * c[j] / h_[i];
      dc[p + j - 1] = j * c[p + 1 + j] / h_[i];
    }
  }
  build_arc_table();
  find_max_curvature();
}

void WaypointSpline::solve_derivatives(const std::vector<Eigen::Vector2d>& pts,
                                       std::vector<std::vector<Eigen::Vector2d>>& D) const {
  const int N = int(pts.size()), n = int(h_.size()), m = m_, p = p_;
  D.assign(std::size_t(N),
           std::vector<Eigen::Vector2d>(std::size_t(m) + 1, Eigen::Vector2d::Zero()));
  for (int k = 0; k < N; ++k) D[k][0] = pts[k];
  if (!closed_) {
    D[0][1] = (pts[1] - pts[0]).normalized();
    D[N - 1][1] = (pts[N - 1] - pts[N - 2]).normalized();
  }
  auto known = [&](int knot) { return !closed_ && (knot == 0 || knot == N - 1); };
  auto column = [&](int knot, int j) { return (closed_ ? knot : knot - 1) * m + (j - 1); };
  const int unknowns = (closed_ ? N : N - 2) * m;
  if (unknowns == 0) return;

  // Derivative maps of the Hermite form: Q^(k)(0) = E0.row(k) gamma, Q^(k)(1) = E1.row(k)
  // gamma, for k = 0..p.
  const Eigen::MatrixXd G = hermite_matrix(m);
  Eigen::MatrixXd E0(p + 1, 2 * m + 2), E1 = Eigen::MatrixXd::Zero(p + 1, 2 * m + 2);
  for (int k = 0; k <= p; ++k) {
    E0.row(k) = factorial(k) * G.row(k);
    for (int j = k; j <= p; ++j) E1.row(k) += factorial(j) / factorial(j - k) * G.row(j);
  }

  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::Matrix<double, Eigen::Dynamic, 2> rhs =
      Eigen::Matrix<double, Eigen::Dynamic, 2>::Zero(unknowns, 2);
  // Unknowns scaled by the local spacing: Y = D_j w^(j-1), as D_j ~ w^(1-j).
  auto knot_scale = [&](int knot) {
    if (closed_) return 0.5 * (h_[(knot + n - 1) % n] + h_[knot % n]);
    if (knot == 0) return h_[0];
    if (knot == N - 1) return h_[n - 1];
    return 0.5 * (h_[knot - 1] + h_[knot]);
  };
  auto add = [&](int row, int knot, int j, double coef) {
    if (j == 0) {
      rhs.row(row) -= coef * D[knot][0].transpose();
    } else if (known(knot)) {
      rhs.row(row) -= coef * D[knot][j].transpose();
    } else {
      triplets.emplace_back(row, column(knot, j), coef / std::pow(knot_scale(knot), j - 1));
    }
  };
  const int first = closed_ ? 0 : 1, last = closed_ ? N - 1 : N - 2;
  for (int i = first; i <= last; ++i) {
    const int L = (i - 1 + n) % n, R = i % n;  // the spans left and right of knot i
    const int knotLL = L, knotC = i, knotRR = (i + 1) % N;
    const double hL = h_[L], hR = h_[R], hmin = std::min(hL, hR);
    for (int k = m + 1; k <= 2 * m; ++k) {
      const int row = column(i, k - m);
      const double sL = std::pow(hmin / hL, k), sR = std::pow(hmin / hR, k);
      for (int l = 0; l <= 2 * m + 1; ++l) {
        const int j = l <= m ? l : l - m - 1;
        add(row, l <= m ? knotLL : knotC, j, sL * E1(k, l) * std::pow(hL, j));
        add(row, l <= m ? knotC : knotRR, j, -sR * E0(k, l) * std::pow(hR, j));
      }
    }
  }
  Eigen::SparseMatrix<double> A(unknowns, unknowns);
  A.setFromTriplets(triplets.begin(), triplets.end());
  A.makeCompressed();
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success)
    throw InvalidArgument("waypoints", "the spline's interpolation system is singular");
  const Eigen::Matrix<double, Eigen::Dynamic, 2> Y = lu.solve(rhs);
  if (!Y.allFinite())
    throw InvalidArgument("waypoints", "the spline through them is not finite (overflow)");
  for (int knot = 0; knot < N; ++knot) {
    if (known(knot)) continue;
    for (int j = 1; j <= m; ++j)
      D[knot][j] = Y.row(column(knot, j)).transpose() / std::pow(knot_scale(knot), j - 1);
  }
}

void WaypointSpline::build_arc_table() {
  const int n = int(h_.size());
  sub_theta_.assign(1, 0.0);
  sub_s_.assign(1, 0.0);
  sub_g_.assign(1, speed(0, 0.0));
  sub_span_.clear();
  knot_s_.assign(1, 0.0);
  for (int i = 0; i < n; ++i) {
    const double a = knots_[i], b = knots_[i + 1];
    auto g = [&](double th) { return speed(i, th); };
    auto total = [&](int K) {
      double sum = 0;
      for (int k = 0; k < K; ++k)
        sum += integrate16(g, a + (b - a) * k / K, k + 1 == K ? b : a + (b - a) * (k + 1) / K);
      return sum;
    };
    // at least 4 pieces: the Newton start of theta_of is then close
    int K = 4;
    double LK = total(K);
    for (; K < 4096; K *= 2) {
      const double L2 = total(2 * K);
      const bool ok = std::abs(L2 - LK) <= 1e-14 * L2;
      if (ok) break;
      LK = L2;
    }
    for (int k = 0; k < K; ++k) {
      const double lo = a + (b - a) * k / K, hi = k + 1 == K ? b : a + (b - a) * (k + 1) / K;
      sub_theta_.push_back(hi);
      sub_s_.push_back(sub_s_.back() + integrate16(g, lo, hi));
      sub_g_.push_back(g(hi));
      sub_span_.push_back(i);
    }
    knot_s_.push_back(sub_s_.back());
  }
  length_ = sub_s_.back();
  if (closed_) knot_s_.pop_back();  // the closing knot is the first waypoint again
  // The global closest-point grid: 16 samples per span.
  samples_.clear();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 16; ++k) samples_.push_back(knots_[i] + h_[i] * k / 16);
  if (!closed_) samples_.push_back(knots_[n]);
}

void WaypointSpline::find_max_curvature() {
  const int n = int(h_.size()), S = 32;
  double best = 0.0;
  for (int i = 0; i < n; ++i) {
    int kbest = 0, kslow = 0;
    double vbest = -1.0, gslow = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= S; ++k) {
      const double th = knots_[i] + h_[i] * k / S;
      const double g = speed(i, th);
      if (!(g >= gslow)) {
        gslow = g;
        kslow = k;
      }
      const double v = std::abs(curvature(i, th));
      if (v > vbest) {
        vbest = v;
        kbest = k;
      }
    }
    // The parameter speed's minimum, refined around the slowest sample: a cusp (the
    // spline reversing, e.g. through collinear waypoints that double back) lies between
    // the samples as a rule.
    {
      double a = knots_[i] + h_[i] * std::max(kslow - 1, 0) / S;
      double b = knots_[i] + h_[i] * std::min(kslow + 1, S) / S;
      const double th =
          golden_section_min([&](double x) { return speed(i, x); }, a, b, 1e-13 * h_[i], 80);
      if (!(std::min(gslow, speed(i, th)) > 1e-8)) {
        std::ostringstream os;
        os << "the spline through them has a cusp (zero parameter speed) in the span from "
              "waypoint "
           << i << " to " << (i + 1) << "; move or add waypoints there";
        throw InvalidArgument("waypoints", os.str());
      }
      vbest = std::max(vbest, std::abs(curvature(i, th)));
    }
    // golden-section maximization of |curvature| on the two sample intervals around it
    double a = knots_[i] + h_[i] * std::max(kbest - 1, 0) / S;
    double b = knots_[i] + h_[i] * std::min(kbest + 1, S) / S;
    auto neg = [&](double th) { return -std::abs(curvature(i, th)); };
    const double th = golden_section_min(neg, a, b, 1e-13 * h_[i], 80);
    best = std::max({best, vbest, -neg(th)});
  }
  max_curvature_ = best;
}

/// The spline as a curve of its parameter theta for the closest-point search (closed:
/// theta unwrapped, period theta_end).
struct SplineCurve {
  const WaypointSpline& sp;

  /// theta reduced to [0, theta_end) (closed) and the number of periods removed.
  double reduce(double th, double& periods) const {
    periods = 0.0;
    if (!sp.closed()) return std::clamp(th, 0.0, sp.theta_end());
    const double T = sp.theta_end();
    periods = std::floor(th / T);
    double r = th - periods * T;
    if (r >= T) {
      r -= T;
      periods += 1;
    }
    return std::max(r, 0.0);
  }
  CurvePoint at(double th) const {
    double periods;
    const double r = reduce(th, periods);
    Eigen::Vector2d d[3];
    sp.eval(sp.span_of(r), r, d, 2);
    return {d[0], d[1], d[2]};
  }
  double step(double th) const {
    double periods;
    return sp.span_length(sp.span_of(reduce(th, periods))) / 8;
  }
  bool periodic() const { return sp.closed(); }
  double lo() const { return 0.0; }
  double hi() const { return sp.theta_end(); }
  std::size_t samples() const { return sp.sample_thetas().size(); }
  double sample(std::size_t k) const { return sp.sample_thetas()[k]; }
  double arc(double th) const {
    double periods;
    const double r = reduce(th, periods);
    return periods * sp.length() + sp.arc(r);
  }
};

}  // namespace detail

namespace {
constexpr double kMaxCoordinate = 1e150;  // squares of chords must not overflow

std::string number(double x) { return detail::format_number(x); }

std::vector<Eigen::Vector2d> checked_points(const WaypointPath::Waypoints& w, bool closed) {
  const Eigen::Index N = w.rows();
  for (Eigen::Index i = 0; i < N; ++i)
    for (int a = 0; a < 2; ++a)
      if (!std::isfinite(w(i, a)) || !(std::abs(w(i, a)) <= kMaxCoordinate)) {
        std::ostringstream os;
        os << "must be finite with |coordinate| <= " << kMaxCoordinate << " m (row " << i << " is ("
           << w(i, 0) << ", " << w(i, 1) << "))";
        throw InvalidArgument("waypoints", os.str());
      }
  std::vector<Eigen::Vector2d> pts;
  for (Eigen::Index i = 0; i < N; ++i) pts.emplace_back(w(i, 0), w(i, 1));
  for (Eigen::Index i = 0; i + 1 < N; ++i)
    if (pts[i] == pts[i + 1]) {
      std::ostringstream os;
      os << "consecutive points must differ (rows " << i << " and " << i + 1 << " are both ("
         << pts[i][0] << ", " << pts[i][1] << "))";
      throw InvalidArgument("waypoints", os.str());
    }
  if (closed && pts.size() >= 2 && pts.front() == pts.back()) pts.pop_back();
  const std::size_t need = closed ? 3 : 2;
  if (pts.size() < need) {
    std::ostringstream os;
    os << "must have at least " << need
       << (closed ? " distinct points for a closed path" : " points") << " (got " << N << " rows)";
    throw InvalidArgument("waypoints", os.str());
  }
  return pts;
}
}  // namespace

WaypointPath::WaypointPath(const Waypoints& waypoints, double speed, bool closed, int degree)
    : waypoints_(waypoints), speed_(speed), closed_(closed), degree_(degree) {
  if (degree < 5 || degree > detail::WaypointSpline::kMaxDegree || degree % 2 == 0)
    throw InvalidArgument("degree", "must be an odd integer in [5, " +
                                        std::to_string(detail::WaypointSpline::kMaxDegree) +
                                        "] (got " + std::to_string(degree) + ")");
  detail::require_positive("speed", speed);
  const std::vector<Eigen::Vector2d> pts = checked_points(waypoints, closed);
  spline_ = std::make_shared<const detail::WaypointSpline>(pts, closed, degree);
  if (!(duration() < detail::kMaxTime))
    throw InvalidArgument("speed", "gives a duration length / speed of " + number(duration()) +
                                       " s, beyond the resolved times (< " +
                                       number(detail::kMaxTime) + " s)");
}

double WaypointPath::length() const { return spline_->length(); }
double WaypointPath::max_curvature() const { return spline_->max_curvature(); }
const std::vector<double>& WaypointPath::waypoint_arc_lengths() const {
  return spline_->knot_arcs();
}

namespace {
/// s in [0, length] (open: value checked in [0, upper], to 1e-12 relative for rounding,
/// then clamped) or reduced to [0, length) (closed).
double path_arc(double s, double length, bool closed, const char* name, double value,
                const char* unit, double upper) {
  if (closed) {
    double r = std::fmod(s, length);
    if (r < 0) r += length;
    return r >= length ? 0.0 : r;
  }
  const double slack = 1e-12 * upper;
  if (!(value >= -slack && value <= upper + slack))
    throw InvalidArgument(name, "must be in [0, " + detail::exact(upper) + "] " + unit +
                                    " on an open WaypointPath (got " + detail::exact(value) + ")");
  return std::clamp(s, 0.0, length);
}
}  // namespace

PathDerivatives WaypointPath::evaluate(double t) const {
  detail::require_time("t", t);
  const detail::WaypointSpline& sp = *spline_;
  const double s = path_arc(speed_ * t, sp.length(), closed_, "t", t, "s", duration());
  int span;
  const double th = sp.theta_of(s, span);
  Eigen::Vector2d d[4];
  sp.eval(span, th, d, 3);
  // Chain rule through dtheta/ds = 1 / g, g = |X'|: g' = X'.X'' / g,
  // g'' = (X''.X'' + X'.X''' - g'^2) / g.
  const double g = d[1].norm(), g1 = d[1].dot(d[2]) / g,
               g2 = (d[2].squaredNorm() + d[1].dot(d[3]) - g1 * g1) / g;
  const double ig = 1.0 / g, ig2 = ig * ig, ig3 = ig2 * ig;
  const Eigen::Vector2d xs = d[1] * ig;
  const Eigen::Vector2d xss = d[2] * ig2 - d[1] * (g1 * ig3);
  const Eigen::Vector2d xsss =
      d[3] * ig3 - d[2] * (3 * g1 * ig3 * ig) + d[1] * ((3 * g1 * g1 * ig - g2) * ig3 * ig);
  const double v = speed_;
  PathDerivatives out;
  out.col(0) = d[0];
  out.col(1) = v * xs;
  out.col(2) = (v * v) * xss;
  out.col(3) = (v * v * v) * xsss;
  detail::require_finite_result("WaypointPath.evaluate", out.data(), 8);
  return out;
}

double WaypointPath::curvature(double s) const {
  detail::require_finite("s", s);
  const detail::WaypointSpline& sp = *spline_;
  const double r = path_arc(s, sp.length(), closed_, "s", s, "m", sp.length());
  int span;
  const double th = sp.theta_of(r, span);
  return sp.curvature(span, th);
}

ClosestPoint WaypointPath::closest_point(double x, double y, std::optional<double> s_guess) const {
  const Eigen::Vector2d q = detail::query_point(x, y, s_guess);
  const detail::WaypointSpline& sp = *spline_;
  const detail::SplineCurve curve{sp};
  const detail::ClosestSearch<detail::SplineCurve> search(curve, q);
  double th;
  if (!s_guess) {
    th = search.global();
  } else {
    const double L = sp.length();
    double periods = 0.0, r = std::clamp(*s_guess, 0.0, L);
    if (closed_) {
      periods = std::floor(*s_guess / L);
      r = std::clamp(*s_guess - periods * L, 0.0, L);
    }
    int span;
    th = periods * sp.theta_end() + sp.theta_of(r, span);
    th = search.local(th);
  }
  double s = curve.arc(th);
  if (!s_guess && closed_ && !(s < sp.length())) s = 0.0;
  if (!closed_ && th <= 0.0) s = 0.0;  // an end exactly
  if (!closed_ && th >= sp.theta_end()) s = sp.length();
  const detail::CurvePoint cp = curve.at(th);
  return detail::closest_at(q, s, s / speed_, cp.p, cp.d1);
}

std::string WaypointPath::repr() const {
  std::ostringstream os;
  os.precision(17);
  os << "WaypointPath(waypoints=[";
  for (Eigen::Index i = 0; i < waypoints_.rows(); ++i)
    os << (i ? ", " : "") << "(" << waypoints_(i, 0) << ", " << waypoints_(i, 1) << ")";
  os << "], speed=" << speed_ << ", closed=" << (closed_ ? "True" : "False")
     << ", degree=" << degree_ << ")";
  return os.str();
}

}  // namespace auvtrack
