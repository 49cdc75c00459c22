#pragma once
// A DDS domain id no other mnemo test or benchmark on this host is using right now. Leases are
// advisory file locks (flock) in $TMPDIR/mnemo-domains/, released when the holder exits or dies,
// so tests run by `ctest -j` never see each other's traffic and no stale state survives a crash.
#include <memory>
#include <string>

namespace mnemo {

class DomainLease {
 public:
  /// Leases the first free id in [first, last], starting from a pid-dependent offset. nullptr
  /// and `error` filled when every id is taken.
  static std::unique_ptr<DomainLease> Acquire(int first, int last, std::string* error);
  /// Default range [100, 230]: deployments use low ids, tests and benchmarks use these.
  static std::unique_ptr<DomainLease> Acquire(std::string* error) { return Acquire(100, 230, error); }

  ~DomainLease();
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;

  int domain_id() const { return domain_id_; }

 private:
  DomainLease(int id, int fd) : domain_id_(id), fd_(fd) {}
  int domain_id_;
  int fd_;
};

}  // namespace mnemo
