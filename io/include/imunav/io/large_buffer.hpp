// Large buffers filled once (CSV columns, the sample vectors of a dataset): on Linux they are
// advised as transparent huge pages (madvise MADV_HUGEPAGE; Debian's default THP mode is
// "madvise"), so that filling them takes one page fault per 2 MiB instead of one per 4 KiB. On a
// one-hour 400 Hz log the faults of fresh 4 KiB pages dominated the parse time
// (docs/performance.md). Elsewhere, and for buffers under 4 MiB, it only reserves.
#pragma once

#include <cstddef>

namespace imunav::io {

// Advises the whole 2 MiB pages inside [data, data + bytes); a no-op when that is not possible.
void advise_huge_pages(const void* data, std::size_t bytes) noexcept;

// v.reserve(n), then advises the reserved storage (before anything touches it).
template <class Vector>
void reserve_large(Vector& v, std::size_t n) {
  v.reserve(n);
  advise_huge_pages(v.data(), v.capacity() * sizeof(typename Vector::value_type));
}

}  // namespace imunav::io
