// Entries by name that the files defining them register from their static
// initialisers (calib commands, dataset kinds, simulation scenarios, job
// blocks), so that adding one touches no central list. A name is registered
// once: a second registration is a programming error (std::logic_error).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace calib {

template <class Entry>
class Registry {
 public:
  // constexpr: a registry defined at namespace scope is ready (constant
  // initialisation) before any file's static initialiser registers into it.
  // `what` names an entry in the error of a second registration.
  constexpr explicit Registry(const char* what) : what_(what) {}

  // Adds `entry` as `name`; std::logic_error "WHAT 'NAME' is registered
  // twice" when the name is taken. Returns true, so that a registration can
  // initialise a static.
  bool Add(const std::string& name, Entry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!entries_) entries_ = std::make_unique<std::map<std::string, Entry>>();
    if (!entries_->emplace(name, std::move(entry)).second) {
      throw std::logic_error(std::string(what_) + " '" + name + "' is registered twice");
    }
    return true;
  }

  // The entry `name`, null when none; it stays where it is while others register.
  const Entry* Find(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!entries_) return nullptr;
    const auto it = entries_->find(name);
    return it == entries_->end() ? nullptr : &it->second;
  }

  // The names, sorted.
  std::vector<std::string> Names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    if (entries_) {
      for (const auto& [name, entry] : *entries_) names.push_back(name);
    }
    return names;
  }

  // A copy of the entries by name, so that running one may register others.
  std::map<std::string, Entry> Entries() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_ ? *entries_ : std::map<std::string, Entry>();
  }

 private:
  mutable std::mutex mutex_;  // registrations may also come later, from worker threads
  const char* what_;
  std::unique_ptr<std::map<std::string, Entry>> entries_;  // made by the first registration
};

}  // namespace calib
