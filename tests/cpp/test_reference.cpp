// The reference generator (reference.hpp, docs/theory.md#reference-generator): the checked
// values of the paper circle, identities that tie every signal to the model, analytic
// derivatives against finite differences, agreement of the two formulations and the paper
// formulation's spurious branch.
#include "checked_values.hpp"
#include "test_helpers.hpp"

#include <stdexcept>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();

SolverOptions tight() {
  SolverOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  return o;
}

// The paper circle, tests/data/checked_values.toml [paper_circle] (given to 12 digits).
const double kGamma = checked("paper_circle", "gamma");
const double kU = checked("paper_circle", "u_R");
const double kV = checked("paper_circle", "v_R");
const double kFu = checked("paper_circle", "F_uR");
const double kFr = checked("paper_circle", "F_rR");
const double kPsi0 = checked("paper_circle", "psi_R0");
// 12 printed digits: 1e-9 relative is three decades above their rounding (5e-13).
const double kRel = checked("paper_circle", "rel_tol");
// The two formulations' agreement (circle; figure-eight outside the window after a sign
// change).
const double kAgreeCircle = checked("formulations", "circle_rel_tol");
const double kAgreeFigureEight = checked("formulations", "figure_eight_rel_tol");
const double kAgreeWindow = checked("formulations", "figure_eight_window");
const double kURTransient = checked("formulations", "u_R0_transient");

void expect_checked_values(const ReferencePoint& p, double beta) {
  EXPECT_TRUE(near_rel(p.v_P, checked("paper_circle", "v_P"), kRel));
  EXPECT_TRUE(near_rel(p.omega, checked("paper_circle", "omega"), kRel));
  EXPECT_TRUE(near_rel(p.gamma, kGamma, kRel));
  EXPECT_TRUE(near_rel(p.u, kU, kRel));
  EXPECT_TRUE(near_rel(p.v, kV, kRel));
  EXPECT_TRUE(near_rel(p.r, checked("paper_circle", "r_R"), kRel));
  EXPECT_TRUE(near_rel(p.psi, beta - kGamma, kRel));
  EXPECT_TRUE(near_rel(p.F_u, kFu, kRel));
  EXPECT_TRUE(near_rel(p.F_r, kFr, kRel));
  // Steady: all rates of the body signals vanish (up to the solver tolerance).
  // If gamma is within 1e-9 relative of the root (dg <= 2.1e-11), then with the fast
  // mode's rate lambda = d(gamma')/d(gamma) ~ -2 /s: |gamma'| <= 4.3e-11,
  // |v'| = v_P |gamma'| <= 4.3e-12, |r'| = |gamma''| = |lambda gamma'| <= 8.6e-11.
  EXPECT_NEAR(p.gamma_dot, 0.0, 5e-11);
  EXPECT_NEAR(p.u_dot, 0.0, 5e-12);
  EXPECT_NEAR(p.v_dot, 0.0, 5e-12);
  EXPECT_NEAR(p.r_dot, 0.0, 1e-10);
}

/// Every signal is tied to the others by the model: u = v_P cos g, v = v_P sin g,
/// psi = beta - g, r = omega - g', the sway equation holds (feasibility), and the
/// open-loop forces give the reference accelerations through the vehicle model.
void expect_identities(const ReferencePoint& p, const VehicleParams& params, double tol) {
  const Vehicle veh(params);
  EXPECT_NEAR(p.u, p.v_P * std::cos(p.gamma), tol);
  EXPECT_NEAR(p.v, p.v_P * std::sin(p.gamma), tol);
  EXPECT_NEAR(p.psi, p.beta - p.gamma, tol);
  EXPECT_NEAR(p.r, p.omega - p.gamma_dot, tol);
  EXPECT_NEAR(p.v_P, std::hypot(p.x_dot, p.y_dot), tol);
  const Vector3 acc = veh.accelerations(Vector3(p.u, p.v, p.r), Forces{p.F_u, p.F_r});
  EXPECT_NEAR(acc[0], p.u_dot, tol);
  EXPECT_NEAR(acc[1], p.v_dot, tol) << "sway equation violated at t = " << p.t;
  EXPECT_NEAR(acc[2], p.r_dot, tol);
}

}  // namespace

TEST(Reference, CheckedValuesOfThePaperCircleSideslip) {
  ReferenceGenerator gen(kPaper, circle());
  EXPECT_TRUE(near_rel(gen.model().quasi_steady_gamma(0.0), kGamma, kRel));
  const ReferencePoint p0 = gen.at(0.0);
  EXPECT_EQ(p0.t, 0.0);
  EXPECT_EQ(p0.beta, 0.0);  // atan2(y', x') = atan2(0, 0.1)
  EXPECT_TRUE(near_rel(p0.psi, kPsi0, kRel));
  expect_checked_values(p0, 0.0);
  // The quasi-steady root is the exact steady state on a circle: nothing drifts. Later
  // times carry the solver's error (at the default rtol 1e-8, atol 1e-10, gamma is off by
  // ~1e-11 at t = 300 s, i.e. r and F_r by ~5e-9 relative), so the 1e-9 check there uses
  // rtol 1e-12, atol 1e-14.
  ReferenceGenerator precise(kPaper, circle(), Formulation::Sideslip, {}, 0.0, tight());
  expect_checked_values(precise.at(300.0), -0.01 * 300.0);
}

TEST(Reference, CheckedValuesOfThePaperCirclePaperFormulation) {
  ReferenceGenerator gen(kPaper, circle(), Formulation::Paper);
  EXPECT_EQ(gen.model().formulation(), Formulation::Paper);
  const ReferencePoint p0 = gen.at(0.0);
  EXPECT_TRUE(near_rel(p0.psi, kPsi0, kRel));
  expect_checked_values(p0, 0.0);
  // The paper formulation integrates u_R and recovers v_R = sqrt(v_P^2 - u_R^2): an error
  // du gives dv = (u_R / v_R) du = 47 du, so with the default atol 1e-10 v_R is only good
  // to ~1e-7 relative later on (measured 1.4e-7 at t = 300 s). With rtol 1e-12,
  // atol 1e-14 the checked values hold there to 1e-9 too.
  ReferenceGenerator precise(kPaper, circle(), Formulation::Paper, {}, 0.0, tight());
  expect_checked_values(precise.at(300.0), -3.0);
}

TEST(Reference, NegativeRateMirrorsTheCircle) {
  // Counter-clockwise circle: omega = +0.01, the mirror image of the paper circle:
  // gamma, v, r, F_r change sign, u and F_u do not.
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    ReferenceGenerator gen(kPaper, std::make_shared<Circle>(10.0, -0.01), f, {}, 0.0, tight());
    const ReferencePoint p = gen.at(50.0);
    EXPECT_TRUE(near_rel(p.omega, 0.01, 1e-12));
    EXPECT_TRUE(near_rel(p.gamma, -kGamma, kRel));
    EXPECT_TRUE(near_rel(p.u, kU, kRel));
    EXPECT_TRUE(near_rel(p.v, -kV, kRel));
    EXPECT_TRUE(near_rel(p.r, -checked("paper_circle", "r_R"), kRel));
    EXPECT_TRUE(near_rel(p.F_u, kFu, kRel));
    EXPECT_TRUE(near_rel(p.F_r, -kFr, kRel));
    // starts at (0, 10) heading -x: beta(0) = pi, beta grows with omega > 0
    EXPECT_TRUE(near_rel(p.beta, M_PI + 0.01 * 50.0, 1e-10));
  }
}

TEST(Reference, IdentitiesHoldOnTheFigureEightBothFormulations) {
  for (Formulation f : {Formulation::Sideslip, Formulation::Paper}) {
    ReferenceGenerator gen(kPaper, figure_eight(0.3), f);
    for (const ReferencePoint& p : gen.sample(600.0, 7.5)) expect_identities(p, kPaper, 1e-12);
  }
  ReferenceGenerator c(kPaper, circle());
  for (const ReferencePoint& p : c.sample(100.0, 10.0)) expect_identities(p, kPaper, 1e-12);
}

TEST(Reference, PathDirectionBetaIsContinuous) {
  // beta(t0) = atan2(y', x') and beta' = omega: over one full circle (clockwise) beta
  // decreases by 2 pi without wrapping, and psi = beta - gamma follows it.
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, {}, 0.0, tight());
  const double T = checked("paper_scenario", "t_end");  // one full circle
  const ReferencePoint end = gen.at(T);
  EXPECT_NEAR(end.beta, -2 * M_PI, 1e-9);
  EXPECT_NEAR(end.psi, -2 * M_PI - kGamma, 1e-9);
  // Figure-eight: beta(t) agrees with atan2(y', x') up to multiples of 2 pi.
  ReferenceGenerator f8(kPaper, figure_eight(0.3), Formulation::Sideslip, {}, 0.0, tight());
  // beta is integrated, so this holds to the solver's error: rtol 1e-12 on |beta| <= 2 pi
  // over ~600 s of steps gives ~1e-10 at most; 1e-9 bound. Consequently the body velocity
  // rotated by psi is the path velocity, to v_P times that.
  for (const ReferencePoint& p : f8.sample(628.0, 20.0)) {
    const double diff = p.beta - std::atan2(p.y_dot, p.x_dot);
    EXPECT_NEAR(wrap_angle(diff), 0.0, 1e-9) << p.t;
    EXPECT_NEAR(p.u * std::cos(p.psi) - p.v * std::sin(p.psi), p.x_dot, 1e-9 * p.v_P) << p.t;
    EXPECT_NEAR(p.u * std::sin(p.psi) + p.v * std::cos(p.psi), p.y_dot, 1e-9 * p.v_P) << p.t;
  }
}

TEST(Reference, AnalyticDerivativesMatchFiniteDifferencesOnTheFigureEight) {
  // Sideslip formulation on FigureEight() (phase 0), sampled with rtol 1e-12, atol 1e-14
  // every h = 0.5 s; fourth-order central differences (test_helpers.hpp). Error budget:
  // - truncation h^4/30 |f^(5)|: the signals vary on the path's time scale (x: 1/w =
  //   100 s, y: 50 s; curvature-driven signals carry harmonics to several times that), so
  //   for x it is (h w)^4/30 = 2e-11 relative, for omega, gamma, r a few 1e-7 relative
  //   (checked: halving h divides these errors by 16);
  // - solver error delta on the integrated states contributes 1.5 delta / h; with
  //   delta ~ 1e-12 that is ~3e-12 absolute, ~1e-8 relative to gamma' (scale 1.4e-3).
  // Bound: 1e-5 of the derivative's largest magnitude over the run (30x above the worst
  // measured, 3e-7 for r and omega); a wrong term or factor is O(1) relative.
  // Exception: the quadratic sway drag Yvv v|v| is only C^1 in v, so where gamma (v_R)
  // crosses zero the third derivative of gamma and r'' = omega'' - gamma''' jump by
  //   J = 4 Yvv v_P gamma'^2 / |m11 - m22|,
  // and the stencil's error there is O(J h) instead of O(h^4) (measured: it halves with
  // h). Within 3 h of those crossings the bound is J h (+ the smooth budget); the analytic
  // derivatives themselves stay continuous there, which is what the reference needs.
  // The first 20 s (start-up transient of the fast mode) are skipped.
  const double h = 0.5, t_end = 640.0;
  ReferenceGenerator gen(kPaper, figure_eight(0.0), Formulation::Sideslip, {}, 0.0, tight());
  const std::vector<ReferencePoint> pts = gen.sample(t_end, h);
  ASSERT_EQ(pts.size(), std::size_t(t_end / h) + 1);

  // gamma's zero crossings and the jump J there.
  struct Crossing {
    double t, J;
  };
  std::vector<Crossing> crossings;
  for (std::size_t i = std::size_t(20.0 / h); i < pts.size(); ++i)
    if ((pts[i].gamma > 0) != (pts[i - 1].gamma > 0))
      crossings.push_back({pts[i].t, 4 * kPaper.Yvv * pts[i].v_P * pts[i].gamma_dot *
                                         pts[i].gamma_dot / (kPaper.m22 - kPaper.m11)});
  // ~0.5 s after omega = 0 at t = 314.16 and 628.32 s
  ASSERT_EQ(crossings.size(), 2u);
  EXPECT_NEAR(crossings[0].t, 315.0, 1.0);
  EXPECT_NEAR(crossings[1].t, 629.0, 1.0);

  struct Pair {
    const char* name;
    double ReferencePoint::* f;
    double ReferencePoint::* df;
  };
  const Pair pairs[] = {
      {"x -> x_dot", &ReferencePoint::x, &ReferencePoint::x_dot},
      {"y -> y_dot", &ReferencePoint::y, &ReferencePoint::y_dot},
      {"x_dot -> x_ddot", &ReferencePoint::x_dot, &ReferencePoint::x_ddot},
      {"y_dot -> y_ddot", &ReferencePoint::y_dot, &ReferencePoint::y_ddot},
      {"psi -> r", &ReferencePoint::psi, &ReferencePoint::r},
      {"u -> u_dot", &ReferencePoint::u, &ReferencePoint::u_dot},
      {"v -> v_dot", &ReferencePoint::v, &ReferencePoint::v_dot},
      {"r -> r_dot", &ReferencePoint::r, &ReferencePoint::r_dot},
      {"gamma -> gamma_dot", &ReferencePoint::gamma, &ReferencePoint::gamma_dot},
      {"beta -> omega", &ReferencePoint::beta, &ReferencePoint::omega},
      {"v_P -> v_P_dot", &ReferencePoint::v_P, &ReferencePoint::v_P_dot},
      {"omega -> omega_dot", &ReferencePoint::omega, &ReferencePoint::omega_dot},
  };
  for (const Pair& pr : pairs) {
    std::vector<double> f, df;
    for (const auto& p : pts) {
      f.push_back(p.*(pr.f));
      df.push_back(p.*(pr.df));
    }
    const double scale = max_abs(df);
    ASSERT_GT(scale, 0.0) << pr.name;
    for (std::size_t i = std::size_t(20.0 / h); i + 2 < pts.size(); ++i) {
      double bound = 1e-5 * scale;
      for (const Crossing& c : crossings)
        if (std::abs(pts[i].t - c.t) <= 3 * h) bound += c.J * h;
      EXPECT_LT(std::abs(fd4(f, i, h) - df[i]), bound)
          << pr.name << " at t = " << pts[i].t << " (scale " << scale << ")";
    }
  }
}

namespace {
/// Largest magnitudes of the compared signals over a run, floored by their steady-circle
/// sizes (r ~ |omega|, accelerations ~ v_P |omega|, F_u ~ 8 N, F_r ~ 0.5 N m) so that
/// signals that are ~0 in steady state are compared on a meaningful scale.
struct Scales {
  double r = 1e-2, acc = 1e-3, F_u = 8.0, F_r = 0.5;
  void include(const ReferencePoint& p) {
    r = std::max(r, std::abs(p.r));
    acc = std::max({acc, std::abs(p.u_dot), std::abs(p.v_dot)});
    F_u = std::max(F_u, std::abs(p.F_u));
    F_r = std::max(F_r, std::abs(p.F_r));
  }
};

void expect_formulations_agree(const ReferencePoint& p, const ReferencePoint& q, const Scales& sc,
                               double tol) {
  // u, v, gamma, psi are O(0.1) m/s or rad: absolute; the rest relative to their scale.
  EXPECT_NEAR(p.u, q.u, tol) << "t = " << p.t;
  EXPECT_NEAR(p.v, q.v, tol) << "t = " << p.t;
  EXPECT_NEAR(p.gamma, q.gamma, tol) << "t = " << p.t;
  EXPECT_NEAR(p.psi, q.psi, tol) << "t = " << p.t;
  EXPECT_NEAR(p.r, q.r, tol * sc.r) << "t = " << p.t;
  EXPECT_NEAR(p.u_dot, q.u_dot, tol * sc.acc) << "t = " << p.t;
  EXPECT_NEAR(p.v_dot, q.v_dot, tol * sc.acc) << "t = " << p.t;
  EXPECT_NEAR(p.F_u, q.F_u, tol * sc.F_u) << "t = " << p.t;
  EXPECT_NEAR(p.F_r, q.F_r, tol * sc.F_r) << "t = " << p.t;
}
}  // namespace

TEST(Reference, FormulationsAgreeOnTheCircleSteadyAndThroughTheTransient) {
  // docs/theory.md#reference-generator: to 1e-8 on the circle, steady and from
  // u_R(0) = 1e-3 (sideslip: gamma0 = acos(1e-3 / v_P)). Both integrated with rtol 1e-12,
  // atol 1e-14 so that the solver's error (the paper formulation amplifies du into
  // dv = (u_R/v_R) du, a factor up to ~50) stays well below 1e-8. The transient is fast (r starts
  // at 240 rad/s, F_u at ~5 kN): sampled every 1 ms for the first 0.1 s.
  for (const ReferenceStart start :
       {ReferenceStart{}, ReferenceStart{std::nullopt, kURTransient}}) {
    ReferenceGenerator a(kPaper, circle(), Formulation::Sideslip, start, 0.0, tight());
    ReferenceGenerator b(kPaper, circle(), Formulation::Paper, start, 0.0, tight());
    std::vector<double> times;
    for (int i = 0; i <= 100; ++i) times.push_back(1e-3 * i);  // the fast start
    for (int i = 1; i <= 300; ++i) times.push_back(0.1 + 0.3 * i);
    times.push_back(300.0);
    times.push_back(628.0);
    std::vector<ReferencePoint> pa, pb;
    Scales sc;
    for (double t : times) {
      pa.push_back(a.at(t));
      pb.push_back(b.at(t));
      sc.include(pa.back());
    }
    for (std::size_t i = 0; i < times.size(); ++i)
      expect_formulations_agree(pa[i], pb[i], sc, kAgreeCircle);
    if (start.u_R0) {
      // The transient is real: from u_R = 1e-3 to the steady state (reached to the paper
      // formulation's accuracy, ~1e-9, hence 1e-7 relative here).
      EXPECT_TRUE(near_rel(pa.front().u, kURTransient, 1e-12));
      EXPECT_TRUE(near_rel(pb.front().u, kURTransient, 1e-12));
      EXPECT_TRUE(near_rel(pa.front().gamma,
                           std::acos(kURTransient / checked("paper_circle", "v_P")), 1e-12));
      EXPECT_GT(sc.r, 100.0);
      EXPECT_TRUE(near_rel(pa.back().u, kU, 1e-7));
      EXPECT_TRUE(near_rel(pb.back().F_r, kFr, 1e-7));
    }
  }
}

TEST(Reference, FormulationsAgreeOnTheFigureEightAwayFromSignChanges) {
  // Figure-eight at phase 0.3 (omega(0) < 0): the curvature changes sign at
  // theta = k pi, i.e. t_k = (k pi - 0.3) / 0.01. The paper formulation switches sigma
  // there while the physical v_R crosses zero ~(m22 - m11)/Yv = 0.5 s later, so the two
  // differ near t_k; outside [t_k, t_k + 10 s] they agree to 1e-6
  // (docs/theory.md#reference-generator).
  // Solver tolerance: just before each t_k, s = |v_R| -> 0 (5e-5 at 0.1 s before) and the
  // paper formulation's v_R = sigma sqrt(v_P^2 - u_R^2) amplifies an error du into
  // dv = (u_R / s) du (~4000x), and v_R' by the fast-mode rate (~2 /s) more. Comparing
  // v_R' to 1e-6 of its scale (2.6e-3) there needs du <~ 1e-13: at rtol 1e-12 the
  // measured difference was 4e-9 (solver, not formulation: it shrinks with the
  // tolerance), so this test runs at rtol 1e-13, atol 1e-15.
  SolverOptions o;
  o.rtol = 1e-13;
  o.atol = 1e-15;
  ReferenceGenerator a(kPaper, figure_eight(0.3), Formulation::Sideslip, {}, 0.0, o);
  ReferenceGenerator b(kPaper, figure_eight(0.3), Formulation::Paper, {}, 0.0, o);
  const std::vector<ReferencePoint> pa = a.sample(1300.0, 0.5), pb = b.sample(1300.0, 0.5);
  ASSERT_EQ(pa.size(), pb.size());
  auto in_window = [](double t) {
    for (int k = 1; k <= 4; ++k) {
      const double tk = (k * M_PI - 0.3) / 0.01;
      if (t >= tk && t <= tk + kAgreeWindow) return true;
    }
    return false;
  };
  Scales sc;
  for (const auto& p : pa) sc.include(p);
  std::size_t compared = 0;
  double worst_inside = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const ReferencePoint &p = pa[i], &q = pb[i];
    if (in_window(p.t)) {
      worst_inside = std::max(worst_inside, std::abs(p.v - q.v));
      continue;
    }
    ++compared;
    expect_formulations_agree(p, q, sc, kAgreeFigureEight);
  }
  EXPECT_GT(compared, pa.size() * 9 / 10);
  // ...and inside the windows they do differ, by far more than 1e-6 (measured: 8.7e-5 in
  // v_R): the switch is real and the comparison outside is not vacuous.
  EXPECT_GT(worst_inside, 1e-5);
}

TEST(Reference, PaperFormulationSpuriousBranchIsInvariant) {
  // u_R = v_P (s = 0) solves the paper formulation's u_R equation exactly:
  //   u_R' = [-m22 v_P v_P' + m11 v_P^2 v_P'/v_P] / ((m11 - m22) v_P) = v_P',
  // so a solution forced onto it would stay there for ever (which is why the paper
  // formulation cannot start with s = 0). Checked where v_P' != 0 on the figure-eight.
  const ReferenceModel model(kPaper, figure_eight(0.0), Formulation::Paper);
  int checked = 0;
  for (double t : {10.0, 40.0, 77.0, 123.0, 200.0, 250.0}) {
    const PathDerivatives D = model.path()->evaluate(t);
    const PathKinematics k = PathKinematics::from(D, t);
    ASSERT_GT(std::abs(k.v_P_dot), 1e-5) << t;
    const double beta = std::atan2(D(1, 1), D(0, 1));
    const ReferenceState dz = model.derivatives(t, ReferenceState(k.v_P, beta));
    EXPECT_TRUE(near_rel(dz[0], k.v_P_dot, 1e-12)) << t;
    EXPECT_TRUE(near_rel(dz[1], k.omega, 1e-15)) << t;
    EXPECT_TRUE(near_rel(model.paper_u_R_rate(t, k.v_P, k), k.v_P_dot, 1e-12)) << t;
    // on the branch v_R = 0 and gamma = 0 whatever the curvature: a wrong reference
    const ReferencePoint p = model.evaluate(t, ReferenceState(k.v_P, beta));
    EXPECT_EQ(p.v, 0.0);
    EXPECT_EQ(p.gamma, 0.0);
    ++checked;
  }
  EXPECT_EQ(checked, 6);
  // ...which is why an accepted solution on it is rejected while the path turns.
  {
    const double t = 40.0;
    const PathDerivatives D = model.path()->evaluate(t);
    const PathKinematics k = PathKinematics::from(D, t);
    const double beta = std::atan2(D(1, 1), D(0, 1));
    EXPECT_THROW(model.check_solution(t, ReferenceState(k.v_P, beta)), InfeasibleReference);
    EXPECT_THROW(model.check_solution(t, ReferenceState(k.v_P * (1 + 1e-12), beta)),
                 InfeasibleReference);
    EXPECT_NO_THROW(model.check_solution(t, ReferenceState(k.v_P * (1 - 1e-12), beta)));
  }
  // At the default tolerance a run through the sign changes either re-converges or says it
  // is stuck; it never returns v_R = 0 silently while the path turns.
  {
    ReferenceGenerator gen(kPaper, figure_eight(0.3), Formulation::Paper);
    try {
      for (const ReferencePoint& p : gen.sample(1300.0, 0.1)) {
        if (std::abs(p.omega) > 1e-4) {
          EXPECT_NE(p.v, 0.0) << "t = " << p.t;
        }
      }
    } catch (const InfeasibleReference& e) {
      EXPECT_NE(std::string(e.what()).find("spurious branch"), std::string::npos) << e.what();
    }
  }
  // The sideslip formulation has no such branch: gamma = 0 is not a solution where the
  // path turns (gamma' = m11 v_P omega / ((m11 - m22) v_P) != 0).
  const ReferenceModel side(kPaper, figure_eight(0.0));
  const PathKinematics k = PathKinematics::from(side.path()->evaluate(40.0), 40.0);
  EXPECT_TRUE(near_rel(side.gamma_rate(40.0, 0.0, k), 215.0 * k.omega / (215.0 - 265.0), 1e-12));
}

TEST(Reference, PaperFormulationCannotStartOnTheSpuriousBranch) {
  // Figure-eight at phase 0: omega(0) = 0, the quasi-steady gamma is 0, u_R0 = v_P, s = 0.
  try {
    ReferenceGenerator gen(kPaper, figure_eight(0.0), Formulation::Paper);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(contains(e.what(), "sideslip")) << e.what();  // suggests the remedy
  }
  // Any start with u_R0 = v_P(t0), e.g. on the circle.
  const double vP = PathKinematics::from(circle()->evaluate(0.0), 0.0).v_P;
  EXPECT_THROW(
      ReferenceGenerator(kPaper, circle(), Formulation::Paper, ReferenceStart{std::nullopt, vP}),
      InvalidArgument);
  EXPECT_THROW(
      ReferenceGenerator(kPaper, circle(), Formulation::Paper, ReferenceStart{0.0, std::nullopt}),
      InvalidArgument);
  // The sideslip formulation starts there without complaint.
  ReferenceGenerator ok(kPaper, figure_eight(0.0));
  const ReferencePoint p = ok.at(0.0);
  EXPECT_EQ(p.gamma, 0.0);
  EXPECT_EQ(p.omega, 0.0);
  ReferenceGenerator ok2(kPaper, circle(), Formulation::Sideslip, ReferenceStart{std::nullopt, vP});
  EXPECT_EQ(ok2.at(0.0).gamma, 0.0);
}

TEST(Reference, GivenGammaZeroConvergesToTheSteadyCircle) {
  // gamma0 = 0.1 (not the steady root): the fast mode (time constant ~0.5 s at these
  // numbers) decays, and after 60 s the reference is the steady circle to 1e-9.
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, ReferenceStart{0.1, std::nullopt},
                         0.0, tight());
  EXPECT_EQ(gen.at(0.0).gamma, 0.1);
  EXPECT_TRUE(near_rel(gen.at(0.0).u, 0.1 * std::cos(0.1), 1e-15));
  EXPECT_TRUE(near_rel(gen.at(60.0).gamma, kGamma, kRel));
  ReferenceGenerator pap(kPaper, circle(), Formulation::Paper, ReferenceStart{0.1, std::nullopt},
                         0.0, tight());
  EXPECT_TRUE(near_rel(pap.at(0.0).u, 0.1 * std::cos(0.1), 1e-15));
  // The paper formulation integrates u_R, and gamma = atan2(v_R, u_R) amplifies its error:
  // d(gamma) = d(u_R) / v_R. With rtol 1e-12 on u_R ~ 0.1 m/s, |d u_R| ~ 1e-13 m/s, so
  // |d gamma| ~ 1e-13 / 2.14e-3 = 4.7e-11 rad, 2.2e-9 relative; 1e-8 allows a factor ~5.
  EXPECT_TRUE(near_rel(pap.at(60.0).gamma, kGamma, 1e-8));
  EXPECT_TRUE(near_rel(pap.at(60.0).u, kU, 1e-11));
}

TEST(Reference, QueriesInAnyOrderAgreeToSolverTolerance) {
  ReferenceGenerator seq(kPaper, figure_eight(0.3));
  ReferenceGenerator rnd(kPaper, figure_eight(0.3));
  const std::vector<double> order = {400.0, 10.0, 399.0, 250.5, 0.0, 600.0, 123.0};
  std::vector<ReferencePoint> r;
  for (double t : order) r.push_back(rnd.at(t));
  std::vector<double> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (double t : sorted) {
    const ReferencePoint p = seq.at(t);
    const auto it = std::find(order.begin(), order.end(), t);
    const ReferencePoint& q = r[std::size_t(it - order.begin())];
    EXPECT_EQ(q.t, t);
    // Different step sequences (a query before the current time restarts from t0), both
    // at rtol 1e-8, atol 1e-10: each carries a global error of up to ~100 local
    // tolerances, i.e. 100 (1e-8 |y| + 1e-10) for |gamma| <= 0.1, |psi| <= 2 pi.
    EXPECT_NEAR(p.gamma, q.gamma, 100 * (1e-8 * 0.1 + 1e-10)) << t;
    EXPECT_NEAR(p.psi, q.psi, 100 * (1e-8 * 2 * M_PI + 1e-10)) << t;
    EXPECT_NEAR(p.F_u, q.F_u, 1e-6 * std::abs(p.F_u) + 1e-6) << t;
  }
  EXPECT_TRUE(throws_invalid([&] { seq.at(-1.0); }, "t"));
  EXPECT_TRUE(throws_invalid([&] { seq.at(std::nan("")); }, "t"));
}

TEST(Reference, StartTimeAndSampleGrid) {
  ReferenceGenerator gen(kPaper, circle(), Formulation::Sideslip, {}, 50.0);
  EXPECT_EQ(gen.t0(), 50.0);
  const ReferencePoint p = gen.at(50.0);
  EXPECT_NEAR(p.x, 10 * std::sin(0.5), 1e-14);
  EXPECT_NEAR(p.beta, std::atan2(-std::sin(0.5), std::cos(0.5)), 1e-15);
  EXPECT_TRUE(throws_invalid([&] { gen.at(49.0); }, "t"));
  const std::vector<ReferencePoint> s = gen.sample(51.05, 0.1);
  ASSERT_EQ(s.size(), 12u);  // 50.0, 50.1, ..., 51.0, 51.05
  EXPECT_EQ(s.front().t, 50.0);
  EXPECT_EQ(s.back().t, 51.05);
  EXPECT_NEAR(s[10].t, 51.0, 1e-12);
}

TEST(TimeGrid, LastPointIsTEnd) {
  const std::vector<double> g = time_grid(0.0, 1.0, 0.1);
  ASSERT_EQ(g.size(), 11u);
  EXPECT_EQ(g.front(), 0.0);
  EXPECT_EQ(g.back(), 1.0);
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], 0.1 * double(i), 1e-15);
  const std::vector<double> h = time_grid(2.0, 3.05, 0.5);
  ASSERT_EQ(h.size(), 4u);  // 2, 2.5, 3, 3.05
  EXPECT_EQ(h.back(), 3.05);
  const double T = checked("paper_scenario", "t_end");  // 2 pi / 0.01
  const std::vector<double> paper = time_grid(0.0, T, checked("paper_scenario", "dt"));
  EXPECT_EQ(double(paper.size()), checked("paper_scenario", "n_samples"));  // 0 .. 628.3, T
  EXPECT_EQ(paper.back(), T);
  EXPECT_EQ(time_grid(0.0, 0.1, 0.1).size(), 2u);
}

TEST(Reference, ParseFormulation) {
  EXPECT_EQ(parse_formulation("sideslip"), Formulation::Sideslip);
  EXPECT_EQ(parse_formulation("paper"), Formulation::Paper);
  EXPECT_EQ(to_string(Formulation::Sideslip), "sideslip");
  EXPECT_EQ(to_string(Formulation::Paper), "paper");
  EXPECT_TRUE(throws_invalid([] { parse_formulation("Paper"); }, "formulation"));
}

TEST(Reference, StreamingSampleHandsOverTheSamePointsInOrder) {
  ReferenceGenerator stored(kPaper, figure_eight(0.3));
  ReferenceGenerator streamed(kPaper, figure_eight(0.3));
  const std::vector<ReferencePoint> want = stored.sample(100.0, 0.5);
  std::vector<ReferencePoint> got;
  streamed.sample(100.0, 0.5, [&got](const ReferencePoint& p) { got.push_back(p); });
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t, want[i].t);
    EXPECT_EQ(got[i].gamma, want[i].gamma);
    EXPECT_EQ(got[i].F_r, want[i].F_r);
  }
  // A throwing sink ends the run with its exception; a null sink is a bad argument.
  int calls = 0;
  EXPECT_THROW(streamed.sample(100.0, 0.5,
                               [&calls](const ReferencePoint& p) {
                                 ++calls;
                                 if (p.t >= 10.0) throw std::runtime_error("enough");
                               }),
               std::runtime_error);
  EXPECT_EQ(calls, 21);
  EXPECT_TRUE(throws_invalid(
      [&streamed] { streamed.sample(100.0, 0.5, std::function<void(const ReferencePoint&)>{}); },
      "sink"));
}
