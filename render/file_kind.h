// What a file is, for the messages that refuse it (a FIFO as the deck, a file where the output
// directory should be): one wording for the deck, the font, the stream's files, the log and the
// movie.
#pragma once

#include <sys/stat.h>

namespace osao {

inline const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  if (S_ISREG(mode)) return "a regular file";  // where a directory is wanted
  return "not a regular file";
}

}  // namespace osao
