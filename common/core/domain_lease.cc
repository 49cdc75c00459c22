#include "core/domain_lease.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>

namespace mnemo {

std::unique_ptr<DomainLease> DomainLease::Acquire(int first, int last, std::string* error) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/mnemo-domains";
  mkdir(dir.c_str(), 0777);  // may exist already
  const int n = last - first + 1;
  const int offset = static_cast<int>(getpid()) % n;
  for (int i = 0; i < n; ++i) {
    const int id = first + (offset + i) % n;
    const std::string path = dir + "/" + std::to_string(id) + ".lock";
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) return std::unique_ptr<DomainLease>(new DomainLease(id, fd));
    close(fd);
  }
  if (error) *error = "no free DDS domain id in [" + std::to_string(first) + ", " + std::to_string(last) + "]";
  return nullptr;
}

DomainLease::~DomainLease() {
  flock(fd_, LOCK_UN);
  close(fd_);
}

}  // namespace mnemo
