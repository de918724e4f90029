#include "identify/export/mbdyn_export.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

#include "support/test_models.hpp"

namespace identify {
namespace {

// A small MBDyn reader for the statements written here: comments (#) removed, statements split
// at ';', each statement "keyword: field, field, ...".
struct Statement {
  std::string keyword;
  std::vector<std::string> fields;
};
std::string Trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\n"), e = s.find_last_not_of(" \t\n");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}
std::vector<Statement> Parse(const std::string& text) {
  std::string clean;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == '#' && !quoted) break;
      clean += c;
    }
    clean += '\n';
  }
  std::vector<Statement> out;
  std::stringstream ss(clean);
  for (std::string st; std::getline(ss, st, ';');) {
    st = Trim(st);
    if (st.empty()) continue;
    const auto colon = st.find(':');
    Statement s{Trim(st.substr(0, colon)), {}};
    std::stringstream fs(st.substr(colon + 1));
    for (std::string f; std::getline(fs, f, ',');) s.fields.push_back(Trim(f));
    out.push_back(s);
  }
  return out;
}
std::vector<Statement> Find(const std::vector<Statement>& all, const std::string& keyword) {
  std::vector<Statement> out;
  for (const auto& s : all)
    if (s.keyword == keyword) out.push_back(s);
  return out;
}
// Stiffness (which = 0) or damping (1) of a "linear viscoelastic generic, matr, 36, matr, 36" law.
Eigen::Matrix<double, 6, 6> Law(const Statement& s, int which) {
  const auto it = std::find(s.fields.begin(), s.fields.end(), "linear viscoelastic generic");
  EXPECT_NE(it, s.fields.end());
  const size_t at = static_cast<size_t>(it - s.fields.begin()) + 1 + 37 * static_cast<size_t>(which);
  EXPECT_EQ(s.fields.at(at), "matr");
  Eigen::Matrix<double, 6, 6> m;
  for (size_t k = 0; k < 36; ++k)
    m(static_cast<Eigen::Index>(k / 6), static_cast<Eigen::Index>(k % 6)) = std::stod(s.fields.at(at + 1 + k));
  return m;
}

TEST(MbdynExport, BodiesMassesInertiasAndHingesReadBackAsTheModel) {
  const ChainModel model = testing::DroopRein();
  const Mbk mbk = testing::StartMbk(model);
  Diagnostics d;
  const auto text = FormatMbdyn(model, mbk, RealiseStateSpace(model, mbk), &d);
  ASSERT_TRUE(text) << d.ToString();
  const auto st = Parse(*text);
  // Statement order of the input manual.
  std::vector<std::string> blocks;
  for (const auto& s : st)
    if (s.keyword == "begin") blocks.push_back(s.fields[0]);
  EXPECT_EQ(blocks, (std::vector<std::string>{"data", "initial value", "control data", "nodes", "elements"}));
  EXPECT_EQ(Find(st, "problem")[0].fields[0], "initial value");
  EXPECT_EQ(Find(st, "structural nodes")[0].fields[0], "5");
  EXPECT_EQ(Find(st, "rigid bodies")[0].fields[0], "4");
  EXPECT_EQ(Find(st, "joints")[0].fields[0], "9");  // clamp + 4 x (total joint, deformable joint)

  const auto bodies = Find(st, "body");
  ASSERT_EQ(bodies.size(), 4u);
  const auto nodes = Find(st, "structural");
  ASSERT_EQ(nodes.size(), 5u);
  for (int b = 0; b < 4; ++b) {
    const RigidBody& body = model.bodies[static_cast<size_t>(b)];
    const auto& f = bodies[static_cast<size_t>(b)].fields;
    ASSERT_EQ(f.size(), 11u);
    EXPECT_EQ(std::stod(f[2]), body.mass);
    EXPECT_EQ(f[3], "null");
    EXPECT_EQ(f[4], "sym");
    const double I[6] = {body.inertia(0, 0), body.inertia(0, 1), body.inertia(0, 2),
                         body.inertia(1, 1), body.inertia(1, 2), body.inertia(2, 2)};
    for (int k = 0; k < 6; ++k) EXPECT_EQ(std::stod(f[5 + static_cast<size_t>(k)]), I[k]);
    // Its node sits at the COG.
    const auto& n = nodes[static_cast<size_t>(b + 1)].fields;
    EXPECT_EQ(n[1], "dynamic");
    for (int a = 0; a < 3; ++a) EXPECT_EQ(std::stod(n[2 + static_cast<size_t>(a)]), body.cog[a]);
  }
  // Each DOF's k and b sit in its joint's law at its component; the total joint frees exactly it.
  std::vector<Statement> deformable, total;
  for (const auto& s : Find(st, "joint")) {
    if (s.fields[1] == "deformable joint") deformable.push_back(s);
    if (s.fields[1] == "total joint") total.push_back(s);
  }
  ASSERT_EQ(deformable.size(), 4u);
  ASSERT_EQ(total.size(), 4u);
  struct Expect {
    const char* dof;
    int joint;
    int comp;
  };
  const Expect expected[] = {{"theta", 0, 4}, {"beta", 1, 4}, {"alpha", 2, 5}, {"zeta", 3, 3}, {"gamma", 3, 4}};
  for (const auto& e : expected) {
    const CompliantDof& dof = model.dofs[static_cast<size_t>(model.FindDof(e.dof))];
    const auto K = Law(deformable[static_cast<size_t>(e.joint)], 0),
               C = Law(deformable[static_cast<size_t>(e.joint)], 1);
    EXPECT_EQ(K(e.comp, e.comp), dof.stiffness.start) << e.dof;
    EXPECT_EQ(C(e.comp, e.comp), dof.damping.start) << e.dof;
    // Pivot of the joint.
    const auto& f = deformable[static_cast<size_t>(e.joint)].fields;
    for (int a = 0; a < 3; ++a) EXPECT_EQ(std::stod(f[6 + static_cast<size_t>(a)]), dof.pivot[a]) << e.dof;
  }
  EXPECT_EQ(Law(deformable[3], 0).cwiseAbs().sum(), 2 * 6.6e8);  // nothing else in the spindle's law
  const auto& spindle = total[3].fields;
  const auto pos = std::find(spindle.begin(), spindle.end(), "position constraint") - spindle.begin();
  EXPECT_EQ(spindle[static_cast<size_t>(pos) + 1], "active");
  const auto ori = std::find(spindle.begin(), spindle.end(), "orientation constraint") - spindle.begin();
  EXPECT_EQ(spindle[static_cast<size_t>(ori) + 1], "inactive");  // zeta about x
  EXPECT_EQ(spindle[static_cast<size_t>(ori) + 2], "inactive");  // gamma about y
  EXPECT_EQ(spindle[static_cast<size_t>(ori) + 3], "active");
  // Header comments name the model and its parameters.
  EXPECT_NE(text->find("# model: DROOP & REIN no486/1\n"), std::string::npos);
  EXPECT_NE(text->find("# parameter k_theta = 2.4e+11 N m/rad\n"), std::string::npos);
  EXPECT_TRUE(Find(st, "gravity").empty());
}

TEST(MbdynExport, CouplingAcrossBodiesIsRefusedWithItsNames) {
  ChainModel model = testing::DroopRein();
  StiffnessCoupling c;
  c.dof_i = 1, c.dof_j = 2, c.coefficient = {0.3, 0.3, 0.3, true};
  model.couplings.push_back(c);
  const Mbk mbk = testing::StartMbk(model);
  Diagnostics d;
  EXPECT_FALSE(FormatMbdyn(model, mbk, RealiseStateSpace(model, mbk), &d));
  EXPECT_EQ(d.first_error().message,
            "MBDyn export: the coupling between DOFs \"beta\" and \"alpha\" joins two different joints; MBDyn's "
            "deformable joints cannot carry it");
}

// The fields of a statement where MBDyn reads an integer: labels, node labels and counts. Every
// other numeric field is a real and must be written as one: MBDyn reads a token of digits alone
// as an integer and wraps it to 32 bits without a word.
std::vector<size_t> IntegerFields(const Statement& s) {
  if (s.keyword == "structural nodes" || s.keyword == "rigid bodies" || s.keyword == "joints" ||
      s.keyword == "forces" || s.keyword == "output precision" || s.keyword == "max iterations")
    return {0};
  if (s.keyword == "structural") return {0};
  if (s.keyword == "body") return {0, 1};
  if (s.keyword == "force") return {0, 2};
  if (s.keyword == "joint" && s.fields.size() > 1) {
    // Node blocks: total joint "node, position (6), position orientation (13), rotation
    // orientation (13)"; deformable joint "node, position (6), orientation (13)".
    if (s.fields[1] == "clamp") return {0, 2};
    if (s.fields[1] == "total joint") return {0, 2, 2 + 33};
    if (s.fields[1] == "deformable joint") return {0, 2, 2 + 20};
  }
  if (s.keyword == "eigenanalysis") {
    for (size_t i = 0; i + 1 < s.fields.size(); ++i)
      if (s.fields[i] == "results output precision") return {i + 1};
  }
  return {};
}

bool DigitsOnly(const std::string& t) {
  const size_t from = !t.empty() && (t[0] == '-' || t[0] == '+') ? 1 : 0;
  return t.size() > from && std::all_of(t.begin() + static_cast<std::ptrdiff_t>(from), t.end(), ::isdigit);
}

// Reports every digits-only token outside the integer fields, as "keyword[field] = token".
std::vector<std::string> IntegerTokensWhereRealsBelong(const std::string& text) {
  std::vector<std::string> out;
  for (const Statement& s : Parse(text)) {
    const std::vector<size_t> ints = IntegerFields(s);
    for (size_t i = 0; i < s.fields.size(); ++i) {
      std::istringstream words(s.fields[i]);
      for (std::string w; words >> w;)
        if (DigitsOnly(w) && std::find(ints.begin(), ints.end(), i) == ints.end())
          out.push_back(s.keyword + "[" + std::to_string(i) + "] = " + w);
    }
  }
  return out;
}

TEST(MbdynExport, EveryRealIsARealLiteralEvenWhenItsValueIsRound) {
  ChainModel model = testing::DroopRein();  // k_theta 2.4e11 and k_beta 1.2e10: round, above 2^31
  model.dofs[1].stiffness = {3e10, 3e10, 3e10, true};
  model.bodies[0].mass = 20000.0;
  const Mbk mbk = testing::StartMbk(model);
  const StateSpaceModel ss = RealiseStateSpace(model, mbk);
  for (bool eigenanalysis : {false, true}) {
    Diagnostics d;
    const auto text = FormatMbdyn(model, mbk, ss, &d, {.eigenanalysis = eigenanalysis});
    ASSERT_TRUE(text) << d.ToString();
    EXPECT_EQ(IntegerTokensWhereRealsBelong(*text), std::vector<std::string>{});
    EXPECT_NE(text->find("240000000000."), std::string::npos);
    EXPECT_NE(text->find("30000000000."), std::string::npos);
    EXPECT_NE(text->find("  output precision: 16;"), std::string::npos);
    const auto eig = Find(Parse(*text), "eigenanalysis");
    EXPECT_EQ(eig.size(), eigenanalysis ? 1u : 0u) << "written commented unless asked for";
    if (eigenanalysis) {
      // h = 2 / |s| at the geometric mean of the modes: a few ms for modes of 36 to 115 Hz.
      const double h = std::stod(eig[0].fields.at(2));
      EXPECT_GT(h, 2.0 / (2 * M_PI * 120.0));
      EXPECT_LT(h, 2.0 / (2 * M_PI * 30.0));
    }
    EXPECT_NE(text->find("eigenanalysis: 0., parameter, "), std::string::npos);
  }
  // The checker itself finds a real written without its trailing point.
  EXPECT_EQ(IntegerTokensWhereRealsBelong("body: 1, 1, 20000, null, sym, 1., 0., 0., 1., 0., 1.;"),
            std::vector<std::string>{"body[2] = 20000"});
}

TEST(MbdynExport, TheExampleBlowCarriesTheModelsTiltOfTheBlowsAlongX) {
  ChainModel model = testing::DroopRein();
  Diagnostics d0;
  const auto plain =
      FormatMbdyn(model, testing::StartMbk(model), RealiseStateSpace(model, testing::StartMbk(model)), &d0);
  ASSERT_TRUE(plain);
  Mbk tilted = testing::StartMbk(model);
  tilted.D_blow.col(0) = Eigen::Vector3d(1.0, 0.02, -0.01);
  Diagnostics d;
  const auto text = FormatMbdyn(model, tilted, RealiseStateSpace(model, tilted), &d);
  ASSERT_TRUE(text) << d.ToString();
  const auto force = Find(Parse(*text), "force");
  ASSERT_EQ(force.size(), 1u);
  // force: 1, absolute, node, position, reference, global, x, y, z, dx, dy, dz, string, "..."
  const Eigen::Vector3d dir(std::stod(force[0].fields[9]), std::stod(force[0].fields[10]),
                            std::stod(force[0].fields[11]));
  EXPECT_NEAR((dir - Eigen::Vector3d(1.0, 0.02, -0.01).normalized()).norm(), 0.0, 1e-15);
  const auto force0 = Find(Parse(*plain), "force");
  EXPECT_EQ(force0[0].fields[9] + force0[0].fields[10] + force0[0].fields[11], "1.0.0.");
}

TEST(MbdynExport, TranslationGravityAndHysteresis) {
  ChainModel model = testing::DroopRein();
  model.gravity.include_stiffness = true;
  model.dofs[4].damping_model = DampingModel::kHysteretic;
  model.dofs[4].loss_factor = {0.1, 0.1, 0.1, true};
  model.dofs[4].damping = {0, 0, 0, true};
  CompliantDof t;
  t.name = "ram_z";
  t.kind = DofKind::kTranslation;
  t.axis = Eigen::Vector3d::UnitZ();
  t.body = 2;
  t.stiffness = {6e8, 6e8, 6e8, true};
  t.damping = {2.3e5, 2.3e5, 2.3e5, true};
  model.dofs.push_back(t);
  const Mbk mbk = testing::StartMbk(model);
  const StateSpaceModel ss = RealiseStateSpace(model, mbk);
  Diagnostics d;
  const auto text = FormatMbdyn(model, mbk, ss, &d);
  ASSERT_TRUE(text) << d.ToString();
  const auto st = Parse(*text);
  ASSERT_EQ(Find(st, "gravity").size(), 2u);  // the control-data flag and the element
  std::vector<Statement> deformable;
  for (const auto& s : Find(st, "joint"))
    if (s.fields[1] == "deformable joint") deformable.push_back(s);
  // Saddle: alpha about z (component 6) and ram_z along z (component 3).
  EXPECT_EQ(Law(deformable[2], 0)(2, 2), 6e8);
  EXPECT_EQ(Law(deformable[2], 1)(2, 2), 2.3e5);
  EXPECT_EQ(Law(deformable[2], 0)(5, 5), 2.9e8);
  // gamma: equivalent viscous damping eta k / w_ref.
  const double b_eq = 0.1 * 6.6e8 / (2 * M_PI * ss.ladders[0].reference_hz);
  EXPECT_NEAR(Law(deformable[3], 1)(4, 4), b_eq, 1e-12 * b_eq);
  EXPECT_NE(text->find("written as the viscous damper"), std::string::npos);
}

}  // namespace
}  // namespace identify
