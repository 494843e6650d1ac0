// Per-iteration CSV files (a header, then one row per iteration whose first
// column is the iteration number) that a resumed process appends to.
// Thread safety: pure functions of the file system's state; one writer per
// file.
#ifndef GAMATR_COMMON_CSV_ROWS_H_
#define GAMATR_COMMON_CSV_ROWS_H_

#include <cstdint>
#include <string>

#include "common/status.h"

namespace gamatr {

// Keeps the header and the rows of iterations 1..keep of the CSV at `path`
// and drops the others (rows a killed process wrote past its last
// checkpoint, which its resumed run writes again). The file is replaced
// atomically (written beside it, then renamed). `last_kept` (may be null)
// receives the last row kept, or "" if none. A missing file is OK and left
// missing.
Status TrimCsvRows(const std::string& path, int64_t keep,
                   std::string* last_kept);

}  // namespace gamatr

#endif  // GAMATR_COMMON_CSV_ROWS_H_
