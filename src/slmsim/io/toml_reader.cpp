#include "slmsim/io/toml_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "slmsim/core/enum_names.hpp"
#include "slmsim/io/model_table.hpp"
#include "slmsim/io/suggest.hpp"

namespace slmsim::io {

namespace {
// A resolved value for messages: "uniform" with quotes, numbers as written.
std::string toml_value_text(const toml::node* n) {
  if (!n) return "(not set)";
  if (auto s = n->value_exact<std::string>()) return '"' + *s + '"';
  if (auto d = n->value_exact<double>()) return fmt::format("{:g}", *d);
  if (auto i = n->value_exact<std::int64_t>()) return fmt::format("{}", *i);
  if (auto b = n->value_exact<bool>()) return *b ? "true" : "false";
  return "(a table or array)";
}

const char* type_name(const toml::node& n) {
  // toml++'s node_type runs none, table, array, string, integer, floating_point, boolean, date, …
  static_assert(static_cast<int>(toml::node_type::boolean) == 6, "toml::node_type order");
  return enum_name(
      n.type(),
      std::array{"a date/time", "a table", "an array", "a string", "an integer", "a number", "a boolean"},
      "a date/time");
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
  if (context_ && context_->catalogue) context_->catalogue->keys.insert(path(key));
  return table_->get(key);
}

bool TomlReader::has(const std::string& key) const {
  if (context_ && context_->catalogue) context_->catalogue->keys.insert(path(key));
  return table_->contains(key);
}

void TomlReader::plausible(const std::string& key, double value, double lo, double hi,
                           const std::string& unit, const std::string& what) const {
  if (value >= lo && value <= hi) return;
  fail(key, fmt::format("{:g} {} is implausible for {} (accepted: {:g} to {:g} {}); units are SI: write "
                        "lengths in m (30 µm = 30e-6, 1 mm = 1e-3), times in s, powers in W",
                        value, unit, what, lo, hi, unit));
}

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

template <class T>
bool TomlReader::read_exact(const std::string& key, T& v, const char* expected) {
  const toml::node* n = node(key);
  if (!n) return false;
  if (auto x = n->value_exact<T>())
    v = *x;
  else
    fail(key, expected);
  return true;
}

std::int64_t TomlReader::integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                                 std::int64_t max) {
  std::int64_t v = fallback;
  if (read_exact(key, v, fmt::format("expected an integer in [{}, {}]", min, max).c_str()) &&
      (v < min || v > max))
    fail(key, fmt::format("{} is out of range; accepted: an integer in [{}, {}]", v, min, max));
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

bool TomlReader::boolean(const std::string& key, bool fallback) {
  bool v = fallback;
  read_exact(key, v, "expected true or false");
  if (resolved_) resolved_->insert_or_assign(key, v);
  return v;
}

std::string TomlReader::string(const std::string& key, const std::string& fallback) {
  std::string v = fallback;
  read_exact(key, v, "expected a string");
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
  if (std::find(choices_.begin(), choices_.end(), key) == choices_.end()) choices_.push_back(key);
  if (context_ && context_->catalogue) context_->catalogue->choices[path(key)] = accepted;
  if (std::find(accepted.begin(), accepted.end(), v) == accepted.end())
    fail(key, fmt::format("'{}' is not accepted; accepted: {}{}", v, fmt::join(accepted, ", "),
                          did_you_mean(v, accepted)));
  return v;
}

std::string TomlReader::choice(const std::string& key, const std::string& fallback) {
  const auto accepted = accepted_keywords(path(key), context_ ? context_->kind : std::string{});
  if (accepted.empty()) throw Error(fmt::format("internal: '{}' has no row in the model table", path(key)));
  return choice(key, fallback, accepted);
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
  if (context_ && context_->catalogue) context_->catalogue->tables.insert(path(key));
  TomlReader r(n ? n->as_table() : nullptr, file_, path(key), sub);
  r.set_context(context_);
  return r;
}

void TomlReader::finish() const {
  std::vector<std::string> unknown;
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (std::find(used_.begin(), used_.end(), key) == used_.end()) unknown.push_back(key);
  }
  // A model chosen on the command line (--set rays.reflectance=static, a sweep over models): the
  // keys of the file's other model are dropped with a note instead of being refused.
  if (context_ && !unknown.empty()) {
    std::vector<std::string> kept;
    const auto& o = context_->overridden;
    for (const auto& u : unknown) {
      const ModeKey* m = find_mode_key(prefix_, u);
      const bool chosen = m && std::find(choices_.begin(), choices_.end(), m->needs) != choices_.end() &&
                          std::find(o.begin(), o.end(), path(m->needs)) != o.end();
      if (!chosen) {
        kept.push_back(u);
        continue;
      }
      context_->notes.push_back(fmt::format(
          "{}: ignored key '{}' of the file: it belongs to {} = {}, and {} = {} was set by --set or [sweep]",
          file_, path(u), path(m->needs), fmt::join(m->values, " or "), path(m->needs),
          resolved_ ? toml_value_text(resolved_->get(m->needs)) : "?"));
    }
    unknown = kept;
  }
  if (unknown.empty()) return;
  const std::string& key = unknown.front();
  const toml::node* n = table_->get(key);
  if (const ModeKey* m = find_mode_key(prefix_, key);
      m && std::find(used_.begin(), used_.end(), m->needs) != used_.end()) {
    std::vector<std::string> quoted;
    for (const auto& v : m->values) quoted.push_back('"' + v + '"');
    const toml::node* mode = resolved_ ? resolved_->get(m->needs) : nullptr;
    throw Error(fmt::format("{}: key '{}' is valid only with {} = {} (here {} = {}); set {} or remove '{}'",
                            where(n), path(key), path(m->needs), fmt::join(quoted, " or "), path(m->needs),
                            toml_value_text(mode), path(m->needs), path(key)));
  }
  if (const MovedKey* m = find_moved_key(prefix_, key))
    throw Error(fmt::format("{}: key '{}' is no longer read: {}", where(n), path(key), m->replacement));
  throw Error(fmt::format("{}: unknown key '{}'{}{}", where(n), path(key), did_you_mean(key, used_),
                          used_.empty() ? "" : fmt::format("; accepted here: {}", fmt::join(used_, ", "))));
}

std::string TomlReader::typo_note() const {
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (std::find(used_.begin(), used_.end(), key) != used_.end()) continue;
    const std::string near = nearest(key, used_);
    if (!near.empty())
      return fmt::format(
          "\n  note: {}: unknown key '{}'; did you mean '{}'? (so '{}' was read with its defaults, "
          "which may be the cause of the error above)",
          where(&v), path(key), near, path(near));
  }
  return {};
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

std::string apply_override(toml::table& root, const std::string& assignment) {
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
      return key;
    }
    auto [it, inserted] = t->insert(part, toml::table{});
    (void)inserted;
    t = it->second.as_table();
    if (!t) throw Error(fmt::format("--set '{}': '{}' is not a table", assignment, part));
    start = dot + 1;
  }
}

void apply_unset(toml::table& root, const std::string& key, const std::string& file) {
  toml::table* t = &root;
  std::size_t start = 0;
  std::string done;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw Error(fmt::format("--unset '{}': empty key component", key));
    std::vector<std::string> present;
    for (const auto& [k, v] : *t) present.emplace_back(k.str());
    if (!t->contains(part))
      throw Error(fmt::format("--unset '{}': {} has no key '{}'{}", key, file,
                              done.empty() ? part : done + "." + part, did_you_mean(part, present)));
    if (dot == std::string::npos) {
      t->erase(part);
      return;
    }
    t = t->get_as<toml::table>(part);
    if (!t) throw Error(fmt::format("--unset '{}': '{}' is not a table", key, part));
    done += (done.empty() ? "" : ".") + part;
    start = dot + 1;
  }
}

}  // namespace slmsim::io
