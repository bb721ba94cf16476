#include "slmsim/io/toml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace slmsim::io {

namespace {
const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date/time";
  }
}
}  // namespace

TomlReader::TomlReader(const toml::table* table, std::string file, std::string prefix, toml::table* resolved)
    : table_(table ? table : &empty_),
      file_(std::move(file)),
      prefix_(std::move(prefix)),
      resolved_(resolved) {}

std::string TomlReader::where(const toml::node* n) const {
  if (n && n->source().begin.line > 0)
    return fmt::format("{}:{}:{}", file_, n->source().begin.line, n->source().begin.column);
  return file_;
}

void TomlReader::fail(const std::string& key, const std::string& message) const {
  const toml::node* n = table_->get(key);
  throw Error(fmt::format("{}: key '{}': {}", where(n), path(key), message));
}

const toml::node* TomlReader::node(const std::string& key) {
  if (std::find(used_.begin(), used_.end(), key) == used_.end()) used_.push_back(key);
  return table_->get(key);
}

bool TomlReader::has(const std::string& key) const { return table_->contains(key); }

double TomlReader::number(const std::string& key, double fallback, const std::string& accepted) {
  const toml::node* n = node(key);
  double v = fallback;
  if (n) {
    if (auto f = n->value_exact<double>())
      v = *f;
    else if (auto i = n->value_exact<std::int64_t>())
      v = static_cast<double>(*i);
    else
      fail(key, fmt::format("expected {}, got {}", accepted, type_name(*n)));
    if (!std::isfinite(v)) fail(key, fmt::format("must be a finite number; accepted: {}", accepted));
  }
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

double TomlReader::positive(const std::string& key, double fallback, const std::string& unit) {
  const double v = number(key, fallback, "a positive number in " + unit);
  if (!(v > 0.0))
    fail(key, fmt::format("must be positive (got {:g}); accepted: a positive number in {}", v, unit));
  return v;
}

double TomlReader::non_negative(const std::string& key, double fallback, const std::string& unit) {
  const double v = number(key, fallback, "a number ≥ 0 in " + unit);
  if (!(v >= 0.0))
    fail(key, fmt::format("must not be negative (got {:g}); accepted: a number ≥ 0 in {}", v, unit));
  return v;
}

std::optional<double> TomlReader::optional_number(const std::string& key, const std::string& accepted) {
  if (!has(key)) {
    node(key);
    return std::nullopt;
  }
  return number(key, 0.0, accepted);
}

std::int64_t TomlReader::integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                                 std::int64_t max) {
  const toml::node* n = node(key);
  std::int64_t v = fallback;
  if (n) {
    if (auto i = n->value_exact<std::int64_t>())
      v = *i;
    else
      fail(key, fmt::format("expected an integer in [{}, {}]", min, max));
    if (v < min || v > max)
      fail(key, fmt::format("{} is out of range; accepted: an integer in [{}, {}]", v, min, max));
  }
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

bool TomlReader::boolean(const std::string& key, bool fallback) {
  const toml::node* n = node(key);
  bool v = fallback;
  if (n) {
    if (auto b = n->value_exact<bool>())
      v = *b;
    else
      fail(key, "expected true or false");
  }
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

std::string TomlReader::string(const std::string& key, const std::string& fallback) {
  const toml::node* n = node(key);
  std::string v = fallback;
  if (n) {
    if (auto s = n->value_exact<std::string>())
      v = *s;
    else
      fail(key, "expected a string");
  }
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

std::string TomlReader::file_path(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return {};
  const auto v = n->value_exact<std::string>();
  if (!v) fail(key, "expected a file path (a string)");
  if (v->empty()) fail(key, "the file path is empty");
  std::filesystem::path f(*v);
  if (f.is_relative() && !file_.empty() && file_.front() != '<')
    f = std::filesystem::path(file_).parent_path() / f;
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(f, ec);
  std::string out = (ec ? f : absolute).lexically_normal().string();
  if (resolved_) resolved_->insert_or_assign(key, out);
  return out;
}

std::string TomlReader::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& accepted) {
  std::string v = string(key, fallback);
  if (std::find(accepted.begin(), accepted.end(), v) == accepted.end())
    fail(key, fmt::format("'{}' is not accepted; accepted: {}", v, fmt::join(accepted, ", ")));
  return v;
}

std::vector<double> TomlReader::numbers(const std::string& key, const std::vector<double>& fallback) {
  const toml::node* n = node(key);
  std::vector<double> v = fallback;
  if (n) {
    const toml::array* a = n->as_array();
    if (!a) fail(key, "expected an array of numbers");
    v.clear();
    for (const auto& e : *a) {
      if (auto f = e.value_exact<double>())
        v.push_back(*f);
      else if (auto i = e.value_exact<std::int64_t>())
        v.push_back(static_cast<double>(*i));
      else
        fail(key, "expected an array of numbers");
      if (!std::isfinite(v.back())) fail(key, "array entries must be finite numbers");
    }
  }
  if (resolved_) {
    toml::array out;
    for (double x : v) out.push_back(x);
    resolved_->insert_or_assign(key, std::move(out));
  }
  return v;
}

Vec3 TomlReader::vec3(const std::string& key, const Vec3& fallback) {
  const auto v = numbers(key, {fallback.x, fallback.y, fallback.z});
  if (v.size() != 3) fail(key, fmt::format("expected 3 numbers [x, y, z], got {}", v.size()));
  return {v[0], v[1], v[2]};
}

TomlReader TomlReader::table(const std::string& key) {
  const toml::node* n = node(key);
  if (n && !n->is_table()) fail(key, "expected a table ([" + path(key) + "])");
  toml::table* sub = nullptr;
  if (resolved_) {
    auto [it, inserted] = resolved_->insert(key, toml::table{});
    (void)inserted;
    sub = it->second.as_table();
  }
  return TomlReader(n ? n->as_table() : nullptr, file_, path(key), sub);
}

void TomlReader::finish() const {
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (std::find(used_.begin(), used_.end(), key) == used_.end()) {
      throw Error(
          fmt::format("{}: unknown key '{}'{}", where(&v), path(key),
                      used_.empty() ? "" : fmt::format("; accepted here: {}", fmt::join(used_, ", "))));
    }
  }
}

toml::table parse_toml_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(fmt::format("{}: {}", path,
                            std::filesystem::exists(path, ec)
                                ? "cannot open the scenario file: not a regular file"
                                : "cannot open the scenario file: no such file"));
  // Refuse an oversized file before reading it into memory.
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxScenarioBytes) throw Error(fmt::format("{}: scenario file larger than 64 MiB", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the scenario file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_toml_text(ss.str(), path);
}

toml::table parse_toml_text(const std::string& text, const std::string& name) {
  if (text.size() > kMaxScenarioBytes) throw Error(fmt::format("{}: scenario file larger than 64 MiB", name));
  try {
    return toml::parse(std::string_view(text), std::string_view(name));
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}:{}: malformed TOML: {}", name, e.source().begin.line,
                            e.source().begin.column, e.description()));
  }
}

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error(fmt::format("--set '{}': expected key=value, e.g. --set time.dt=1e-8", assignment));
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  toml::table parsed;
  bool ok = true;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    ok = false;
  }
  toml::table* t = &root;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw Error(fmt::format("--set '{}': empty key component", assignment));
    if (dot == std::string::npos) {
      // The value parsed as TOML only when it defined exactly "v" (else it is taken as a string).
      const toml::node* v = ok && parsed.size() == 1 ? parsed.get("v") : nullptr;
      if (v)
        t->insert_or_assign(part, *v);
      else
        t->insert_or_assign(part, value);
      return;
    }
    auto [it, inserted] = t->insert(part, toml::table{});
    (void)inserted;
    t = it->second.as_table();
    if (!t) throw Error(fmt::format("--set '{}': '{}' is not a table", assignment, part));
    start = dot + 1;
  }
}

}  // namespace slmsim::io
