// Up-front checks of the files a tool will write or read, so that a bad
// path is rejected (exit 2, naming the flag) before any work is done, and
// reading a whole file.
// Thread safety: pure functions of the file system's state.
#ifndef GAMATR_COMMON_PATHS_H_
#define GAMATR_COMMON_PATHS_H_

#include <string>

#include "common/status.h"

namespace gamatr {

// OK if `path` can be created or overwritten: its directory exists and is
// writable, and `path` is not a directory (an existing file must be
// writable). The message starts with `field`.
Status CheckWritableFile(const std::string& field, const std::string& path);

// OK if `path` is a readable regular file that is not empty.
Status CheckReadableFile(const std::string& field, const std::string& path);

// The whole content of the file at `path` into *out (IoError naming the
// path if it cannot be opened or read).
Status ReadFileToString(const std::string& path, std::string* out);

}  // namespace gamatr

#endif  // GAMATR_COMMON_PATHS_H_
