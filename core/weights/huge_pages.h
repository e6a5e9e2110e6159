#pragma once
// Transparent huge pages for big fresh buffers (Linux; elsewhere a no-op). Writing a 100 MB weight
// matrix for the first time in 4 KiB pages costs one page fault per page, and unmapping it as many
// page-table entries; 2 MiB pages cut both, which matters where THP is in "madvise" mode (only
// advised ranges get huge pages). Advise before the first write: pages already present stay small.
#include <cstddef>

namespace cw {

// Advises huge pages for the whole pages inside [data, data + bytes) when the buffer spans at least
// two huge pages (smaller ones gain nothing). Returns whether the advice was given and accepted.
bool advise_huge_pages(void* data, std::size_t bytes);

}  // namespace cw
