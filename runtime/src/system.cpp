#include "qsc/runtime/system.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace qsc::runtime {
namespace {

using nlohmann::json;

double Number(const json& node, const std::string& path) {
  double value = NAN;
  if (node.is_number()) {
    value = node.get<double>();
  } else if (node.is_string()) {
    const std::string text = node.get<std::string>();
    char* end = nullptr;
    if (const auto slash = text.find('/'); slash != std::string::npos) {
      const double p = std::strtod(text.substr(0, slash).c_str(), &end);
      const double q = std::strtod(text.substr(slash + 1).c_str(), &end);
      value = p / q;
    } else {
      value = std::strtod(text.c_str(), &end);
      if (end == nullptr || *end != '\0') value = NAN;
    }
  }
  if (!std::isfinite(value)) throw SystemError(path + ": expected a finite number");
  return value;
}

std::vector<double> Vector(const json& node, const std::string& path, std::size_t length) {
  if (!node.is_array() || node.size() != length)
    throw SystemError(path + ": expected an array of " + std::to_string(length) + " numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < length; ++i) v.push_back(Number(node[i], path + "[" + std::to_string(i) + "]"));
  return v;
}

const json& Field(const json& object, const std::string& path, const char* key) {
  if (!object.is_object() || !object.contains(key)) throw SystemError(path + "." + key + ": missing required key");
  return object.at(key);
}

BoxD Box(const json& node, const std::string& path, std::size_t n) {
  if (node.is_object() && node.contains("hypercube")) {
    const double h = Number(node["hypercube"], path + ".hypercube");
    return BoxD{std::vector<double>(n, -h), std::vector<double>(n, h)};
  }
  return BoxD{Vector(Field(node, path, "lower"), path + ".lower", n), Vector(Field(node, path, "upper"), path + ".upper", n)};
}

}  // namespace

bool BoxD::Contains(const std::vector<double>& x) const {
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

LinearSystem ReadSystem(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) throw SystemError("cannot open " + path.string());
  json root;
  try {
    root = json::parse(in);
  } catch (const json::exception& e) {
    throw SystemError(std::string("$: malformed JSON: ") + e.what());
  }
  LinearSystem s;
  if (root.is_object() && root.contains("name") && root["name"].is_string()) s.name = root["name"];
  const json& system = Field(root, "$", "system");
  const json& A = Field(system, "$.system", "A");
  if (!A.is_array() || A.empty()) throw SystemError("$.system.A: expected a square matrix");
  const std::size_t n = A.size();
  for (std::size_t i = 0; i < n; ++i) s.A.push_back(Vector(A[i], "$.system.A[" + std::to_string(i) + "]", n));
  const json& B = Field(system, "$.system", "B");
  if (!B.is_array() || B.size() != n || !B[0].is_array() || B[0].empty())
    throw SystemError("$.system.B: expected " + std::to_string(n) + " rows");
  for (std::size_t i = 0; i < n; ++i) s.B.push_back(Vector(B[i], "$.system.B[" + std::to_string(i) + "]", B[0].size()));
  if (system.contains("disturbance")) s.W = Box(system["disturbance"], "$.system.disturbance", n);
  const json& output = Field(root, "$", "output");
  s.step = Vector(Field(output, "$.output", "step"), "$.output.step", n);
  s.offset = output.contains("offset") ? Vector(output["offset"], "$.output.offset", n) : std::vector<double>(n, 0.0);
  const json& sets = Field(root, "$", "sets");
  s.K = Box(Field(sets, "$.sets", "K"), "$.sets.K", n);
  s.H = Box(Field(sets, "$.sets", "H"), "$.sets.H", n);
  s.J = sets.contains("J") ? Box(sets["J"], "$.sets.J", n) : s.H;
  return s;
}

}  // namespace qsc::runtime
