#pragma once
// Memory for the readers' large buffers (the ASTERIX import, PLOTS.csv) in transparent huge pages (2 MiB). Under a hypervisor a
// page fault is costly: filling a buffer of 4 KiB pages faults once per page, and the faults cost
// more than writing the bytes. A huge page faults once per 2 MiB. Internal to scenarios/io.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>
#include <vector>

namespace regbench::scenarios::huge_pages {

constexpr std::size_t kHuge = std::size_t{2} << 20;

// Asks for huge pages on the 2 MiB-aligned part of a buffer about to be filled. Only a hint.
inline void advise(const void* p, std::size_t bytes) {
  const auto at = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t begin = (at + kHuge - 1) & ~(kHuge - 1), end = (at + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// madvise(advice) on the whole pages that [p, p + bytes) touches.
inline void advise_pages(const void* p, std::size_t bytes, int advice) {
  if (bytes == 0) return;
  static const std::uintptr_t page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t at = reinterpret_cast<std::uintptr_t>(p) / page * page;
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes + page - 1) / page * page;
  ::madvise(reinterpret_cast<void*>(at), end - at, advice);
}

// The pages of [p, p + bytes) faulted in at once by one system call rather than a fault each, as
// for writing (anonymous memory) or for reading (a mapped file). A hint: nothing where the system
// cannot; what they hold does not change.
inline void populate(const void* p, std::size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  advise_pages(p, bytes, MADV_POPULATE_WRITE);
#endif
}
inline void populate_for_reading(const void* p, std::size_t bytes) {
#ifdef MADV_POPULATE_READ
  advise_pages(p, bytes, MADV_POPULATE_READ);
#endif
}

// v.reserve(n) with its storage advised (the vector's storage is not aligned: its first and last
// partial huge pages stay small ones). For storage filled over time, while other memory is given
// back: its pages are taken as they are written.
template <class T>
void reserve(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  advise(v.data(), v.capacity() * sizeof(T));
}

// The same, the storage faulted in at once (its partial huge pages too, by one call): for storage
// about to be filled whole.
template <class T>
void reserve_faulted_in(std::vector<T>& v, std::size_t n) {
  reserve(v, n);
  populate(v.data(), v.capacity() * sizeof(T));
}

// An anonymous mapping of whole huge pages, aligned to one, not initialised (the system gives
// zeroed pages as they are first written). Movable, not copyable; bytes() may be 0 (no mapping).
class Mapping {
 public:
  Mapping() = default;
  explicit Mapping(std::size_t bytes) : bytes_((bytes + kHuge - 1) & ~(kHuge - 1)) {
    if (bytes_ == 0) return;
    void* p = ::mmap(nullptr, bytes_ + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    const auto at = reinterpret_cast<std::uintptr_t>(p), aligned = (at + kHuge - 1) & ~(kHuge - 1);
    if (aligned > at) ::munmap(p, aligned - at);  // the slack before and after the aligned part
    if (at + kHuge > aligned) ::munmap(reinterpret_cast<void*>(aligned + bytes_), at + kHuge - aligned);
    data_ = reinterpret_cast<char*>(aligned);
    ::madvise(data_, bytes_, MADV_HUGEPAGE);  // a hint
  }
  Mapping(Mapping&& o) noexcept : data_(std::exchange(o.data_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}
  Mapping& operator=(Mapping&& o) noexcept {
    if (this != &o) {
      release();
      data_ = std::exchange(o.data_, nullptr);
      bytes_ = std::exchange(o.bytes_, 0);
    }
    return *this;
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  ~Mapping() { release(); }

  char* data() const { return data_; }
  std::size_t bytes() const { return bytes_; }
  // The storage given back to the system.
  void release() {
    if (data_) ::munmap(data_, bytes_);
    data_ = nullptr;
    bytes_ = 0;
  }

 private:
  char* data_ = nullptr;
  std::size_t bytes_ = 0;
};

// n values of a trivially copyable T in a Mapping, not initialised: for index arrays,
// which are written before they are read.
template <class T>
class Array {
 public:
  Array() = default;
  explicit Array(std::size_t n) : map_(n * sizeof(T)), n_(n) {}
  T* data() const { return reinterpret_cast<T*>(map_.data()); }
  std::size_t size() const { return n_; }
  T& operator[](std::size_t i) const { return data()[i]; }

 private:
  Mapping map_;
  std::size_t n_ = 0;
};

}  // namespace regbench::scenarios::huge_pages
