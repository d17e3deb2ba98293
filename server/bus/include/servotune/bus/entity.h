// One RAII owner per DDS entity (STYLE.md "Bus code"): the handle is deleted with its owner, so an
// error path never leaks a reader or a participant. Deleting a parent deletes its children in
// Cyclone; owners are declared parent first so children go first.
#pragma once

#include <dds/dds.h>

#include <utility>

namespace servotune::bus {

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { Reset(); }
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      Reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }

  void Reset() {
    // A child already deleted with its parent returns DDS_RETCODE_BAD_PARAMETER: nothing to do.
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

}  // namespace servotune::bus
