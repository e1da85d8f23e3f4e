#pragma once
/// \file no_malloc.hpp
/// With the CMake option PSVF_CHECK_MALLOC (which defines PSVF_CHECK_MALLOC and
/// EIGEN_RUNTIME_NO_MALLOC for psvf::core and its users), the per-tick calls open a scope in
/// which any Eigen heap allocation fails an Eigen assertion (in builds with assertions on).
/// Without the option PSVF_NO_MALLOC_SCOPE() expands to nothing.
#include <Eigen/Core>

namespace psvf::detail {

#if defined(PSVF_CHECK_MALLOC) && defined(EIGEN_RUNTIME_NO_MALLOC)
/// Forbids Eigen heap allocation while alive; restores the previous setting on exit.
class NoMallocScope {
 public:
  NoMallocScope() noexcept : previous_(Eigen::internal::is_malloc_allowed()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoMallocScope() { Eigen::internal::set_is_malloc_allowed(previous_); }
  NoMallocScope(const NoMallocScope&) = delete;
  NoMallocScope& operator=(const NoMallocScope&) = delete;

 private:
  bool previous_;
};
#define PSVF_NO_MALLOC_SCOPE() ::psvf::detail::NoMallocScope psvf_no_malloc_scope_
#else
#define PSVF_NO_MALLOC_SCOPE() static_cast<void>(0)
#endif

}  // namespace psvf::detail
