#pragma once
// What both kinds of `.qsct` file share: the byte writer and the bounds-checked reader, the
// checksum, and the leading fields (magic, version, the TableHeader), for the memoryless
// (table_binary.cpp) and the memory (memory_table_binary.cpp) tables.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime::qsct {

/// The version field tells the kinds apart: a table of cells, or a finite-state machine.
inline constexpr std::uint32_t kCellsVersion = 1;
inline constexpr std::uint32_t kMemoryVersion = 2;

class Writer {
 public:
  template <class T>
  void Put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    out_.append(raw, sizeof(T));
  }
  void Text(const std::string& s) {
    Put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

/// Reads what a Writer put, throwing TableError ("qsct: truncated while reading ...") instead of
/// reading past the end.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  T Get(const char* what) {
    if (bytes_.size() - at_ < sizeof(T)) throw TableError(std::string("qsct: truncated while reading ") + what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::string Text(const char* what);
  std::size_t remaining() const { return bytes_.size() - at_; }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

/// The checksum that ends every file: FNV-1a (64 bit) of the bytes before it.
std::uint64_t Fnv1a(std::string_view bytes);

/// The version of a file that starts with the magic "QSCT" and a version, else 0.
std::uint32_t Version(std::string_view bytes);

/// Starts a file: magic, `version`, n, m, the alphabet's size, spec name, objective, grid and
/// alphabet (exact text and double each).
Writer BeginFile(std::uint32_t version, const TableHeader& table);
/// Ends it with the FNV-1a checksum of every byte before.
std::string EndFile(Writer& w);

/// Checks the magic, the checksum and the version (naming the other kind when it is that one),
/// reads the leading fields into `table` and returns a reader of what follows them, up to the
/// checksum. The exact fields are not checked here (CheckExactFields, once the table is read).
Reader BeginRead(std::string_view bytes, std::uint32_t version, TableHeader& table);

}  // namespace qsc::runtime::qsct
