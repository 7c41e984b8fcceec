#include "qsct_format.hpp"

#include <cmath>
#include <vector>

namespace qsc::runtime::qsct {

std::uint64_t Fnv1a(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;  // 0xcbf29ce484222325, FNV-1a's 64-bit offset basis
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

std::string KindName(std::uint32_t version) {
  return version == kCellsVersion ? "a table of cells (version 1)" : "a memory table (version 2)";
}

// Well-formed UTF-8 (no overlong forms, surrogates or code points beyond U+10FFFF): the texts of
// a table end up in JSON, which holds nothing else.
bool IsUtf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = byte(i);
    std::size_t extra = 0;
    std::uint32_t code = 0, least = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      extra = 1, code = c & 0x1f, least = 0x80;
    } else if ((c & 0xf0) == 0xe0) {
      extra = 2, code = c & 0x0f, least = 0x800;
    } else if ((c & 0xf8) == 0xf0) {
      extra = 3, code = c & 0x07, least = 0x10000;
    } else {
      return false;
    }
    if (s.size() - i <= extra) return false;
    for (std::size_t k = 1; k <= extra; ++k) {
      if ((byte(i + k) & 0xc0) != 0x80) return false;
      code = code << 6 | (byte(i + k) & 0x3f);
    }
    if (code < least || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return false;
    i += extra + 1;
  }
  return true;
}

}  // namespace

std::string Reader::Text(const char* what) {
  const std::uint32_t length = Get<std::uint32_t>(what);
  if (bytes_.size() - at_ < length) throw TableError(std::string("qsct: bad text length in ") + what);
  std::string s(bytes_.substr(at_, length));
  if (!IsUtf8(s)) throw TableError(std::string("qsct: the ") + what + " is not UTF-8 text");
  at_ += length;
  return s;
}

std::uint32_t Version(std::string_view bytes) {
  if (bytes.size() < 8 || bytes.substr(0, 4) != "QSCT") return 0;
  std::uint32_t version;
  std::memcpy(&version, bytes.data() + 4, 4);
  return version;
}

Writer BeginFile(std::uint32_t version, const TableHeader& table) {
  const std::size_t n = table.step.size();
  const std::size_t m = table.inputs.empty() ? 0 : table.inputs[0].size();
  Writer w;
  w.bytes() = "QSCT";
  w.Put<std::uint32_t>(version);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(n));
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(m));
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(table.inputs.size()));
  w.Text(table.spec_name);
  w.Text(table.objective);
  for (std::size_t i = 0; i < n; ++i) {
    w.Text(table.step_exact[i]);
    w.Put<double>(table.step[i]);
    w.Text(table.offset_exact[i]);
    w.Put<double>(table.offset[i]);
  }
  for (std::size_t u = 0; u < table.inputs.size(); ++u)
    for (std::size_t j = 0; j < m; ++j) {
      w.Text(table.inputs_exact[u][j]);
      w.Put<double>(table.inputs[u][j]);
    }
  return w;
}

std::string EndFile(Writer& w) {
  w.Put<std::uint64_t>(Fnv1a(w.bytes()));
  return std::move(w.bytes());
}

Reader BeginRead(std::string_view bytes, std::uint32_t version, TableHeader& table) {
  if (bytes.size() < 12 || bytes.substr(0, 4) != "QSCT") throw TableError("qsct: not a .qsct file (bad magic)");
  std::uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (Fnv1a(bytes.substr(0, bytes.size() - 8)) != stored) throw TableError("qsct: checksum mismatch (corrupted or truncated)");
  Reader r(bytes.substr(0, bytes.size() - 8));
  r.Get<std::uint32_t>("magic");
  if (const std::uint32_t found = r.Get<std::uint32_t>("version"); found != version) {
    if (found == kCellsVersion || found == kMemoryVersion)
      throw TableError("qsct: " + KindName(found) + ", not " + KindName(version));
    throw TableError("qsct: unsupported version " + std::to_string(found));
  }
  const std::uint32_t n = r.Get<std::uint32_t>("n"), m = r.Get<std::uint32_t>("m");
  const std::uint32_t inputs = r.Get<std::uint32_t>("inputs");
  if (n == 0 || n > 16 || m == 0 || m > 64 || inputs == 0 || inputs > (1u << 20))
    throw TableError("qsct: implausible dimensions");
  // Every component of the alphabet takes at least 12 bytes: refuse counts the file cannot hold
  // before allocating for them.
  if (r.remaining() < static_cast<std::uint64_t>(inputs) * m * 12 + static_cast<std::uint64_t>(n) * 40)
    throw TableError("qsct: truncated (fewer bytes than the dimensions need)");
  table.spec_name = r.Text("spec name");
  table.objective = r.Text("objective");
  for (std::uint32_t i = 0; i < n; ++i) {
    table.step_exact.push_back(r.Text("step"));
    table.step.push_back(r.Get<double>("step"));
    table.offset_exact.push_back(r.Text("offset"));
    table.offset.push_back(r.Get<double>("offset"));
    if (!(table.step.back() > 0) || !std::isfinite(table.step.back()) || !std::isfinite(table.offset.back()))
      throw TableError("qsct: grid step must be positive and finite");
  }
  table.inputs.assign(inputs, std::vector<double>(m));
  table.inputs_exact.assign(inputs, std::vector<std::string>(m));
  for (std::uint32_t u = 0; u < inputs; ++u)
    for (std::uint32_t j = 0; j < m; ++j) {
      table.inputs_exact[u][j] = r.Text("input");
      table.inputs[u][j] = r.Get<double>("input");
    }
  return r;
}

}  // namespace qsc::runtime::qsct
