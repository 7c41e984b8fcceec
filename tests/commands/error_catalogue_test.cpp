// docs/errors.md against the commands and the sources: every example there gives its exit code
// and message, and every message a throw site or an error line of the commands can print is
// listed there.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "shell_command.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path kSource = QSC_SOURCE_DIR;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Entry {
  int line;
  int code;
  std::string message;  // with <placeholders>
  std::string example;  // empty: none (the catalogue says why in its text)
};

// The rows "| code | `message` | `example` |" of the catalogue's tables.
std::vector<Entry> CatalogueEntries() {
  std::istringstream doc(Slurp(kSource / "docs" / "errors.md"));
  const std::regex row(R"(^\| (\d+) \| `([^`]+)`.* \| (`([^`]+)`|—) \|$)");
  std::vector<Entry> entries;
  std::string text;
  for (int line = 1; std::getline(doc, text); ++line) {
    std::smatch m;
    if (std::regex_match(text, m, row)) entries.push_back({line, std::stoi(m[1]), m[2], m[4]});
  }
  return entries;
}

// The fixed parts of a message: the text between its <placeholders>.
std::vector<std::string> FixedParts(const std::string& message) {
  std::vector<std::string> parts;
  std::size_t at = 0;
  while (at < message.size()) {
    const std::size_t open = message.find('<', at);
    const std::size_t close = open == std::string::npos ? open : message.find('>', open);
    const std::size_t end = close == std::string::npos ? message.size() : open;
    if (end > at) parts.push_back(message.substr(at, end - at));
    at = close == std::string::npos ? message.size() : close + 1;
  }
  return parts;
}

std::string Quoted(const std::string& word) {
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

using qsc::testing::CommandResult;

// Runs an example from the source directory, the words qsc-synth and qsc-run replaced by the
// built commands, "OUT" (alone or before a '/') by `out`, "&&" joining commands that prepare it.
CommandResult RunExample(const std::string& example, const fs::path& out) {
  std::istringstream words(example);
  std::string word, command = "cd " + Quoted(kSource.string()) + " &&";
  while (words >> word) {
    if (word == "&&") {
      command += " &&";
      continue;
    }
    if (word == "qsc-synth") word = QSC_SYNTH_EXE;
    if (word == "qsc-run") word = QSC_RUN_EXE;
    if (word == "OUT" || word.starts_with("OUT/")) word = out.string() + word.substr(3);
    command += " " + Quoted(word);
  }
  return qsc::testing::RunShell(command + " 2>&1 < /dev/null");
}

TEST(ErrorCatalogue, EveryExampleGivesItsCodeAndMessage) {
  const std::vector<Entry> entries = CatalogueEntries();
  ASSERT_GE(entries.size(), 100u) << "docs/errors.md: its tables were not recognized";
  const fs::path temp = fs::temp_directory_path() / ("qsc_errors_" + std::to_string(::getpid()));
  fs::remove_all(temp);
  fs::create_directories(temp);
  int examples = 0;
  for (const Entry& entry : entries) {
    if (entry.example.empty()) continue;
    ++examples;
    const fs::path out = temp / std::to_string(entry.line);
    const CommandResult result = RunExample(entry.example, out);
    const std::string where = "docs/errors.md:" + std::to_string(entry.line) + ": " + entry.example;
    EXPECT_EQ(result.status, entry.code) << where << "\n" << result.output;
    std::size_t at = 0;
    for (const std::string& part : FixedParts(entry.message)) {
      const std::size_t found = result.output.find(part, at);
      EXPECT_NE(found, std::string::npos) << where << ": no \"" << part << "\" (in order) in\n" << result.output;
      if (found == std::string::npos) break;
      at = found + part.size();
    }
  }
  EXPECT_GE(examples, 60);
  fs::remove_all(temp);
}

// The string literals of a C++ statement, unescaped, in order.
std::vector<std::string> Literals(const std::string& statement) {
  std::vector<std::string> literals;
  for (std::size_t i = 0; i < statement.size(); ++i) {
    if (statement[i] != '"' || (i > 0 && statement[i - 1] == '\'')) continue;  // not '"'
    std::string literal;
    for (++i; i < statement.size() && statement[i] != '"'; ++i) {
      if (statement[i] == '\\' && i + 1 < statement.size()) {
        ++i;
        literal += statement[i] == 'n' ? '\n' : statement[i];
      } else {
        literal += statement[i];
      }
    }
    literals.push_back(literal);
  }
  return literals;
}

// From `begin` to the first ';' outside string and character literals.
std::string Statement(const std::string& text, std::size_t begin) {
  char quote = 0;
  for (std::size_t i = begin; i < text.size(); ++i) {
    const char c = text[i];
    if (quote) {
      if (c == '\\') ++i;
      else if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == ';') {
      return text.substr(begin, i - begin);
    }
  }
  return text.substr(begin);
}

// The first literal of a message that identifies it: at least 8 characters once the command's
// prefix and the surrounding blanks are gone, and not a JSON path.
std::string Identifying(const std::vector<std::string>& literals) {
  static const std::regex prefix(R"(^qsc-(synth|run)( [a-z]+)?: )");
  for (std::string literal : literals) {
    literal = std::regex_replace(literal, prefix, "");
    const std::size_t first = literal.find_first_not_of(" \n");
    if (first == std::string::npos) continue;
    literal = literal.substr(first, literal.find_last_not_of(" \n") - first + 1);
    if (literal[0] == '$' || literal.size() < 8) continue;
    return literal;
  }
  return "";
}

TEST(ErrorCatalogue, EveryMessageInTheSourcesIsCatalogued) {
  const std::string doc = Slurp(kSource / "docs" / "errors.md");
  // The exceptions the commands report to the user (the rest are internal errors, listed by
  // hand), and the lines that print an error themselves.
  const std::set<std::string> reported{"SpecError",  "BudgetExceeded", "UnreadableInput", "JsonSyntaxError",
                                       "TableError", "TableUnreadable", "SystemError",     "ConfigError",
                                       "OutputError", "invalid_argument"};
  const std::vector<std::string> printing{"std::cerr << \"qsc-", "std::cerr << app.get_name()", "Say(program"};
  std::vector<std::string> missing;
  int messages = 0;
  for (const char* dir : {"synth", "runtime"}) {  // every component, and the commands
    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(kSource / dir))
      if (entry.path().extension() == ".cpp" || entry.path().extension() == ".hpp") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      const std::string text = Slurp(file);
      std::vector<std::size_t> sites;
      for (std::size_t at = text.find("throw "); at != std::string::npos; at = text.find("throw ", at + 1)) {
        std::size_t end = at + 6;
        while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '_' || text[end] == ':')) ++end;
        const std::string name = text.substr(at + 6, end - at - 6);
        const std::size_t colon = name.rfind(':');
        if (reported.count(colon == std::string::npos ? name : name.substr(colon + 1))) sites.push_back(at);
      }
      for (const std::string& pattern : printing)
        for (std::size_t at = text.find(pattern); at != std::string::npos; at = text.find(pattern, at + 1)) sites.push_back(at);
      for (const std::size_t at : sites) {
        const std::string literal = Identifying(Literals(Statement(text, at)));
        if (literal.empty()) continue;  // the message is made elsewhere, or is only a path
        ++messages;
        if (doc.find(literal) == std::string::npos)
          missing.push_back(fs::relative(file, kSource).string() + ":" +
                            std::to_string(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n') + 1) +
                            ": \"" + literal + "\"");
      }
    }
  }
  EXPECT_GE(messages, 100);
  std::string list;
  for (const std::string& m : missing) list += "\n  " + m;
  EXPECT_TRUE(missing.empty()) << missing.size() << " messages not in docs/errors.md (add an entry):" << list;
}

}  // namespace
