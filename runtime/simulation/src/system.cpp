#include "qsc/runtime/simulation/system.hpp"

#include <fstream>
#include <sstream>

#include "qsc/runtime/base/json_tree.hpp"

namespace qsc::runtime {
namespace {

std::string Indexed(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

// A JSON number stands for its lexeme (0.1 is 1/10); strings such as "1/3" or "2.5e-3" are numbers too.
Rational Number(const JsonNode& node, const std::string& path) {
  std::optional<Rational> value;
  if (node.kind == JsonNode::Kind::kNumber || node.kind == JsonNode::Kind::kString) value = ParseRational(node.text);
  if (!value) throw SystemError(path + ": expected a finite number");
  return *value;
}

RationalVector Vector(const JsonNode& node, const std::string& path, std::size_t length) {
  if (node.kind != JsonNode::Kind::kArray || node.items.size() != length)
    throw SystemError(path + ": expected an array of " + std::to_string(length) + " numbers");
  RationalVector v;
  for (std::size_t i = 0; i < length; ++i) v.push_back(Number(node.items[i], Indexed(path, i)));
  return v;
}

const JsonNode& Field(const JsonNode& object, const std::string& path, const char* key) {
  const JsonNode* node = object.kind == JsonNode::Kind::kObject ? object.Find(key) : nullptr;
  if (node == nullptr) throw SystemError(path + "." + key + ": missing required key");
  return *node;
}

RationalBox Box(const JsonNode& node, const std::string& path, std::size_t n) {
  if (const JsonNode* h = node.kind == JsonNode::Kind::kObject ? node.Find("hypercube") : nullptr) {
    const Rational half = Number(*h, path + ".hypercube");
    return RationalBox{RationalVector(n, -half), RationalVector(n, half)};
  }
  return RationalBox{Vector(Field(node, path, "lower"), path + ".lower", n),
                     Vector(Field(node, path, "upper"), path + ".upper", n)};
}

RationalMatrix Alphabet(const JsonNode& node, const std::string& path, std::size_t m) {
  if (node.kind == JsonNode::Kind::kObject && node.Find("uniform")) {
    const std::string at = path + ".uniform";
    const JsonNode& uniform = *node.Find("uniform");
    const RationalVector step = Vector(Field(uniform, at, "step"), at + ".step", m);
    for (std::size_t i = 0; i < m; ++i)
      if (step[i] <= 0) throw SystemError(Indexed(at + ".step", i) + ": must be positive");
    RationalMatrix alphabet;
    try {
      alphabet = UniformAlphabet(step, Vector(Field(uniform, at, "lower"), at + ".lower", m),
                                 Vector(Field(uniform, at, "upper"), at + ".upper", m));
    } catch (const std::length_error&) {
      throw SystemError(at + ": more than " + std::to_string(kMaxAlphabet) + " inputs");
    }
    if (alphabet.empty()) throw SystemError(at + ": empty alphabet");
    return alphabet;
  }
  const JsonNode& values = Field(node, path, "values");
  if (values.kind != JsonNode::Kind::kArray || values.items.empty() || values.items.size() > kMaxAlphabet)
    throw SystemError(path + ".values: expected a non-empty array of inputs");
  RationalMatrix alphabet;
  for (std::size_t i = 0; i < values.items.size(); ++i)
    alphabet.push_back(Vector(values.items[i], Indexed(path + ".values", i), m));
  return alphabet;
}

std::vector<double> Doubles(const RationalVector& v) {
  std::vector<double> d;
  for (const Rational& x : v) d.push_back(NearestDouble(x));
  return d;
}

BoxD Doubles(const RationalBox& box) { return BoxD{Doubles(box.lower), Doubles(box.upper)}; }

}  // namespace

bool BoxD::Contains(const std::vector<double>& x) const {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] < lower[i] || x[i] > upper[i]) return false;
  return true;
}

bool RationalBox::Contains(const RationalVector& x) const {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] < lower[i] || x[i] > upper[i]) return false;
  return true;
}

std::vector<double> LinearSystem::Next(const std::vector<double>& x, const std::vector<double>& u,
                                       const std::vector<double>& w) const {
  std::vector<double> y(n(), 0.0);
  for (std::size_t i = 0; i < n(); ++i) {
    for (std::size_t j = 0; j < n(); ++j) y[i] += A[i][j] * x[j];
    for (std::size_t j = 0; j < m(); ++j) y[i] += B[i][j] * u[j];
    if (!w.empty()) y[i] += w[i];
  }
  return y;
}

LinearSystem FromExact(std::string name, ExactSystem exact) {
  LinearSystem s;
  s.name = std::move(name);
  for (const auto& row : exact.A) s.A.push_back(Doubles(row));
  for (const auto& row : exact.B) s.B.push_back(Doubles(row));
  if (exact.W) s.W = Doubles(*exact.W);
  for (const auto& u : exact.inputs) s.inputs.push_back(Doubles(u));
  s.step = Doubles(exact.step);
  s.offset = Doubles(exact.offset);
  s.K = Doubles(exact.K);
  s.H = Doubles(exact.H);
  s.J = Doubles(exact.J);
  s.exact = std::move(exact);
  return s;
}

RationalMatrix UniformAlphabet(const RationalVector& step, const RationalVector& lower, const RationalVector& upper,
                               std::size_t max_count) {
  const std::size_t m = step.size();
  std::vector<mpz_class> first(m), last(m);
  mpz_class count = 1;
  for (std::size_t i = 0; i < m; ++i) {
    const Rational from = lower[i] / step[i], to = upper[i] / step[i];
    mpz_cdiv_q(first[i].get_mpz_t(), from.get_num_mpz_t(), from.get_den_mpz_t());
    mpz_fdiv_q(last[i].get_mpz_t(), to.get_num_mpz_t(), to.get_den_mpz_t());
    if (first[i] > last[i]) return {};
    count *= last[i] - first[i] + 1;
  }
  if (count > max_count) throw std::length_error("uniform alphabet of " + count.get_str() + " inputs");
  RationalMatrix alphabet;
  std::vector<mpz_class> k = first;
  for (;;) {
    RationalVector u(m);
    for (std::size_t i = 0; i < m; ++i) u[i] = Rational(k[i]) * step[i];
    alphabet.push_back(std::move(u));
    std::size_t i = m;
    while (i > 0 && k[i - 1] == last[i - 1]) k[i - 1] = first[i - 1], --i;
    if (i == 0) break;
    ++k[i - 1];
  }
  return alphabet;
}

LinearSystem ReadSystem(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw SystemError("cannot open " + path.string());
  std::ostringstream content;
  content << in.rdbuf();
  JsonNode root;
  try {
    root = ParseJsonTree(content.str());
  } catch (const JsonSyntaxError& e) {
    throw SystemError(e.json_path() + ": malformed JSON: " + e.what());
  }
  std::string name;
  if (const JsonNode* node = root.kind == JsonNode::Kind::kObject ? root.Find("name") : nullptr)
    if (node->kind == JsonNode::Kind::kString) name = node->text;
  ExactSystem s;
  const JsonNode& system = Field(root, "$", "system");
  const JsonNode& A = Field(system, "$.system", "A");
  if (A.kind != JsonNode::Kind::kArray || A.items.empty()) throw SystemError("$.system.A: expected a square matrix");
  const std::size_t n = A.items.size();
  for (std::size_t i = 0; i < n; ++i) s.A.push_back(Vector(A.items[i], Indexed("$.system.A", i), n));
  const JsonNode& B = Field(system, "$.system", "B");
  if (B.kind != JsonNode::Kind::kArray || B.items.size() != n || B.items[0].kind != JsonNode::Kind::kArray ||
      B.items[0].items.empty())
    throw SystemError("$.system.B: expected " + std::to_string(n) + " rows");
  const std::size_t m = B.items[0].items.size();
  for (std::size_t i = 0; i < n; ++i) s.B.push_back(Vector(B.items[i], Indexed("$.system.B", i), m));
  if (const JsonNode* w = system.Find("disturbance")) s.W = Box(*w, "$.system.disturbance", n);
  s.inputs = Alphabet(Field(root, "$", "input"), "$.input", m);
  const JsonNode& output = Field(root, "$", "output");
  s.step = Vector(Field(output, "$.output", "step"), "$.output.step", n);
  for (std::size_t i = 0; i < n; ++i)
    if (s.step[i] <= 0) throw SystemError(Indexed("$.output.step", i) + ": must be positive");
  s.offset = output.Find("offset") ? Vector(*output.Find("offset"), "$.output.offset", n) : RationalVector(n, Rational(0));
  const JsonNode& sets = Field(root, "$", "sets");
  s.K = Box(Field(sets, "$.sets", "K"), "$.sets.K", n);
  s.H = Box(Field(sets, "$.sets", "H"), "$.sets.H", n);
  s.J = sets.Find("J") ? Box(*sets.Find("J"), "$.sets.J", n) : s.H;
  return FromExact(std::move(name), std::move(s));
}

}  // namespace qsc::runtime
