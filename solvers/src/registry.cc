#include "qtune/solvers/registry.h"

#include <algorithm>
#include <cctype>
#include <mutex>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "builtin_optimizers.h"
#include "qtune/core/error.h"
#include "qtune/core/text.h"
#include "qtune/solvers/pipeline.h"

namespace qtune::solvers {
namespace {

// The shipped optimizers (builtin_optimizers.cc), then those registered at run time, in order; under the lock
// by RegisterOptimizer. Entries are never removed, so pointers to them stay valid.
struct Registry {
  std::mutex mutex;
  std::vector<std::unique_ptr<OptimizerDescriptor>> entries;
};

void CheckName(std::string_view name, std::string_view who) {
  const bool ok = !name.empty() && std::none_of(name.begin(), name.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return c == '+' || std::isspace(u) || std::isupper(u) || u < 0x20 || u == 0x7f;
  });
  if (!ok)
    throw InvalidInput(fmt::format("RegisterOptimizer: {}: name '{}' must be non-empty, lower case, without '+' or "
                                   "white space", who, Printable(name)));
}

bool Spells(const OptimizerDescriptor& d, std::string_view name) {
  return d.name == name || std::find(d.aliases.begin(), d.aliases.end(), name) != d.aliases.end();
}

void Check(const OptimizerDescriptor& d, const std::vector<std::unique_ptr<OptimizerDescriptor>>& existing) {
  const std::string who = d.name.empty() ? std::string("an optimizer") : fmt::format("'{}'", Printable(d.name));
  CheckName(d.name, who);
  for (const auto& a : d.aliases) CheckName(a, who);
  if (!d.make) throw InvalidInput(fmt::format("RegisterOptimizer: {} has no factory", who));
  for (const auto& e : existing) {
    if (Spells(*e, d.name)) throw InvalidInput(fmt::format("RegisterOptimizer: {} is already registered", who));
    for (const auto& a : d.aliases)
      if (Spells(*e, a))
        throw InvalidInput(fmt::format("RegisterOptimizer: {}: alias '{}' is already registered", who, a));
  }
}

Registry& TheRegistry() {
  static Registry* registry = [] {
    auto* r = new Registry;  // never destroyed: descriptors outlive every static that may hold a pointer
    for (auto& d : BuiltinOptimizers()) {
      Check(d, r->entries);
      r->entries.push_back(std::make_unique<OptimizerDescriptor>(std::move(d)));
    }
    return r;
  }();
  return *registry;
}

std::vector<std::string> NamesWithRole(OptimizerDescriptor::Role role) {
  std::vector<std::string> names;
  for (const OptimizerDescriptor* d : Optimizers())
    if (d->role == role) names.push_back(d->name);
  return names;
}

std::string Expected() {
  return fmt::format("expected {}, or a pipeline GLOBAL+REFINER such as pso+bobyqa", fmt::join(SolverNames(), ", "));
}

const OptimizerDescriptor& Find(std::string_view name) {
  const OptimizerDescriptor* d = FindOptimizer(name);
  if (!d) throw InvalidInput(fmt::format("unknown optimizer '{}' ({})", Printable(name), Expected()));
  return *d;
}

}  // namespace

const OptimizerDescriptor& RegisterOptimizer(OptimizerDescriptor descriptor) {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  Check(descriptor, r.entries);
  r.entries.push_back(std::make_unique<OptimizerDescriptor>(std::move(descriptor)));
  return *r.entries.back();
}

std::vector<const OptimizerDescriptor*> Optimizers() {
  Registry& r = TheRegistry();
  std::lock_guard lock(r.mutex);
  std::vector<const OptimizerDescriptor*> out;
  for (const auto& e : r.entries) out.push_back(e.get());
  return out;
}

const OptimizerDescriptor* FindOptimizer(std::string_view name) {
  for (const OptimizerDescriptor* d : Optimizers())
    if (Spells(*d, name)) return d;
  return nullptr;
}

std::unique_ptr<opt::Solver> MakeSolver(std::string_view name) {
  using Role = OptimizerDescriptor::Role;
  const auto plus = name.find('+');
  if (plus == std::string_view::npos) return Find(name).make();
  const std::string_view first = name.substr(0, plus), second = name.substr(plus + 1);
  if (second.find('+') != std::string_view::npos)
    throw InvalidInput(fmt::format("optimizer '{}': a pipeline has two stages, GLOBAL+REFINER", Printable(name)));
  const OptimizerDescriptor* global = FindOptimizer(first);
  if (first.empty() || (global && global->role == Role::kRefiner))
    throw InvalidInput(fmt::format("optimizer '{}': a pipeline needs a global stage first ({}), then a refiner",
                                   Printable(name), fmt::join(NamesWithRole(Role::kGlobal), ", ")));
  const OptimizerDescriptor& global_stage = Find(first);  // an unknown first stage is named as such
  const OptimizerDescriptor* refiner = FindOptimizer(second);
  if (!refiner || refiner->role != Role::kRefiner)
    throw InvalidInput(fmt::format("optimizer '{}': the second stage must be a refiner ({})", Printable(name),
                                   fmt::join(NamesWithRole(Role::kRefiner), ", ")));
  return std::make_unique<Pipeline>(global_stage.make(), refiner->make());
}

std::vector<std::string> SolverNames() {
  std::vector<std::string> names;
  for (const OptimizerDescriptor* d : Optimizers()) names.push_back(d->name);
  return names;
}

}  // namespace qtune::solvers
