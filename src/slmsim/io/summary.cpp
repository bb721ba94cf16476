#include "slmsim/io/summary.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <sstream>

#include "slmsim/io/output.hpp"

namespace slmsim::io {

struct Summary::Impl {
  toml::table root;
  toml::table& parent(const std::string& path, std::string& leaf) {
    toml::table* t = &root;
    std::size_t start = 0;
    while (true) {
      const auto dot = path.find('.', start);
      if (dot == std::string::npos) {
        leaf = path.substr(start);
        return *t;
      }
      auto [it, ins] = t->insert(path.substr(start, dot - start), toml::table{});
      (void)ins;
      t = it->second.as_table();
      start = dot + 1;
    }
  }
};

Summary::Summary() : impl_(std::make_unique<Impl>()) {}
Summary::~Summary() = default;
Summary::Summary(Summary&&) noexcept = default;
Summary& Summary::operator=(Summary&&) noexcept = default;

void Summary::set(const std::string& path, double v) {
  std::string leaf;
  // JSON has no inf/nan: store them as strings so the file stays valid.
  if (std::isfinite(v))
    impl_->parent(path, leaf).insert_or_assign(leaf, v);
  else
    impl_->parent(path, leaf).insert_or_assign(leaf, std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
}
void Summary::set(const std::string& path, std::int64_t v) {
  std::string leaf;
  impl_->parent(path, leaf).insert_or_assign(leaf, v);
}
void Summary::set(const std::string& path, bool v) {
  std::string leaf;
  impl_->parent(path, leaf).insert_or_assign(leaf, v);
}
void Summary::set(const std::string& path, const std::string& v) {
  std::string leaf;
  impl_->parent(path, leaf).insert_or_assign(leaf, v);
}

void Summary::list(const std::string& path) {
  std::string leaf;
  auto& parent = impl_->parent(path, leaf);
  if (!parent.contains(leaf)) parent.insert(leaf, toml::array{});
}

void Summary::append(const std::string& path, const std::string& value) {
  list(path);
  std::string leaf;
  if (auto* a = impl_->parent(path, leaf).get_as<toml::array>(leaf)) a->push_back(value);
}

std::string Summary::json() const {
  std::ostringstream ss;
  ss << toml::json_formatter(impl_->root) << "\n";
  return ss.str();
}

void Summary::write(const std::filesystem::path& file) const { write_file_atomic(file, json()); }

}  // namespace slmsim::io
