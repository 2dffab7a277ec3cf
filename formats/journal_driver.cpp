// journal_driver: POSIX file I/O for HDF5 with a redo journal of metadata writes
// (journal_driver.hpp says why). The I/O half follows HDF5 1.10's sec2 driver: one file
// descriptor, pread/pwrite, the end of allocation kept in memory, flock for HDF5's lock.
#include "formats/journal_driver.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <vector>

namespace jamlines::hdf5 {
namespace {

constexpr char kMagic[8] = {'J', 'L', 'J', 'R', 'N', 'L', '0', '1'};
constexpr std::uint32_t kRecordMagic = 0x4A4C5243u;  // "JLRC"
/// Largest address: as sec2, the largest off_t.
constexpr haddr_t kMaxAddr = (static_cast<haddr_t>(1) << (8 * sizeof(off_t) - 1)) - 1;

/// The journal's first bytes: which file (device, inode) its records belong to.
struct JournalHeader {
  char magic[8];
  std::uint64_t dev;
  std::uint64_t ino;
};
/// Before each record's bytes. crc covers addr, size and the bytes.
struct RecordHeader {
  std::uint32_t magic;
  std::uint32_t crc;
  std::uint64_t addr;
  std::uint64_t size;
};
static_assert(sizeof(JournalHeader) == 24 && sizeof(RecordHeader) == 24);

std::uint32_t record_crc(std::uint64_t addr, std::uint64_t size, const void* bytes) {
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(&addr), sizeof addr);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(&size), sizeof size);
  return static_cast<std::uint32_t>(crc32_z(crc, static_cast<const Bytef*>(bytes), size));
}

struct Record {
  haddr_t addr;
  std::vector<unsigned char> bytes;
};

/// The driver's file. `pub` first: HDF5 sees a pointer to it.
struct JournalFile {
  H5FD_t pub;
  int fd = -1;
  int jfd = -1;            ///< the journal; -1 when none is held
  bool writer = false;     ///< opened read-write: journals its metadata writes
  std::string journal;     ///< the journal's path
  off_t journal_end = 0;   ///< where the next record goes
  bool write_failed = false;  ///< a write failed (disk full?): keep the journal on close
  haddr_t eoa = 0;
  haddr_t eof = 0;
  dev_t dev = 0;
  ino_t ino = 0;
  std::vector<Record> overlay;  ///< a reader's records of a killed writer, in write order
};

void push_error(const char* func, hid_t major, hid_t minor, const std::string& msg) {
  H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, major, minor, "%s", msg.c_str());
}

bool write_all(int fd, const void* buf, std::size_t size, off_t offset) {
  const auto* p = static_cast<const unsigned char*>(buf);
  while (size > 0) {
    const ssize_t n = pwrite(fd, p, size, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
    offset += n;
  }
  return true;
}

/// Reads the complete records of the journal `jfd` that belong to (dev, ino); stops at
/// the first torn or foreign one.
std::vector<Record> read_records(int jfd, dev_t dev, ino_t ino) {
  struct stat st;
  if (fstat(jfd, &st) != 0 || st.st_size < static_cast<off_t>(sizeof(JournalHeader))) return {};
  std::vector<unsigned char> all(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < all.size()) {
    const ssize_t n = pread(jfd, all.data() + got, all.size() - got, static_cast<off_t>(got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  JournalHeader h;
  std::memcpy(&h, all.data(), sizeof h);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.dev != static_cast<std::uint64_t>(dev) ||
      h.ino != static_cast<std::uint64_t>(ino))
    return {};
  std::vector<Record> out;
  std::size_t at = sizeof h;
  while (got - at >= sizeof(RecordHeader)) {
    RecordHeader r;
    std::memcpy(&r, all.data() + at, sizeof r);
    at += sizeof r;
    if (r.magic != kRecordMagic || r.size > got - at) break;
    const unsigned char* bytes = all.data() + at;
    if (record_crc(r.addr, r.size, bytes) != r.crc) break;
    out.push_back({r.addr, std::vector<unsigned char>(bytes, bytes + r.size)});
    at += r.size;
  }
  return out;
}

/// Cuts the journal back to a fresh header for this file.
bool reset_journal(JournalFile& f) {
  JournalHeader h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.dev = static_cast<std::uint64_t>(f.dev);
  h.ino = static_cast<std::uint64_t>(f.ino);
  if (ftruncate(f.jfd, 0) != 0 || !write_all(f.jfd, &h, sizeof h, 0)) return false;
  f.journal_end = sizeof h;
  return true;
}

void close_fds(JournalFile* f) {
  if (f->fd >= 0) close(f->fd);
  if (f->jfd >= 0) close(f->jfd);  // releases its flock
  delete f;
}

/// Read-write: takes the journal (exclusively), replays what a killed writer left, and
/// starts it afresh. Fails when another process holds the journal.
bool open_writer_journal(JournalFile& f, bool truncated) {
  f.jfd = open(f.journal.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (f.jfd < 0) {
    push_error("journal_open", H5E_VFL, H5E_CANTOPENFILE, "cannot create the journal " + f.journal + ": " + std::strerror(errno));
    return false;
  }
  if (flock(f.jfd, LOCK_EX | LOCK_NB) != 0 && errno != ENOSYS) {
    push_error("journal_open", H5E_VFL, H5E_CANTLOCKFILE,
               "unable to lock the journal " + f.journal + ": another process is writing or reading the file");
    return false;
  }
  if (!truncated) {
    for (const Record& r : read_records(f.jfd, f.dev, f.ino))
      if (!write_all(f.fd, r.bytes.data(), r.bytes.size(), static_cast<off_t>(r.addr))) {
        push_error("journal_open", H5E_VFL, H5E_WRITEERROR, "cannot replay the journal " + f.journal + ": " + std::strerror(errno));
        return false;
      }
  }
  if (!reset_journal(f)) {
    push_error("journal_open", H5E_VFL, H5E_WRITEERROR, "cannot write the journal " + f.journal + ": " + std::strerror(errno));
    return false;
  }
  return true;
}

/// Read-only: overlays the records of a killed writer (one that no longer holds the
/// journal) and keeps a shared lock on the journal while the file is open.
void open_reader_journal(JournalFile& f) {
  const int jfd = open(f.journal.c_str(), O_RDONLY | O_CLOEXEC);
  if (jfd < 0) return;
  struct stat st;
  if (fstat(jfd, &st) != 0 || st.st_size <= static_cast<off_t>(sizeof(JournalHeader)) ||
      flock(jfd, LOCK_SH | LOCK_NB) != 0) {
    close(jfd);  // nothing to overlay, or a live writer: its journal is not ours to read
    return;
  }
  f.overlay = read_records(jfd, f.dev, f.ino);
  if (f.overlay.empty()) {
    close(jfd);
    return;
  }
  f.jfd = jfd;
  for (const Record& r : f.overlay) f.eof = std::max<haddr_t>(f.eof, r.addr + r.bytes.size());
}

H5FD_t* drv_open(const char* name, unsigned flags, hid_t /*fapl*/, haddr_t maxaddr) {
  if (name == nullptr || *name == '\0' || maxaddr == 0 || maxaddr == HADDR_UNDEF || maxaddr > kMaxAddr) {
    push_error("journal_open", H5E_ARGS, H5E_BADVALUE, "invalid file name or address range");
    return nullptr;
  }
  // O_TRUNC is not passed: the file is emptied only once the journal's lock is held, so
  // that creating over a file that another writer is writing fails without harming it.
  int o = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  auto* f = new JournalFile();
  f->fd = open(name, o | O_CLOEXEC, 0666);
  struct stat st;
  if (f->fd < 0 || fstat(f->fd, &st) != 0) {
    push_error("journal_open", H5E_FILE, H5E_CANTOPENFILE, std::string("unable to open file: ") + std::strerror(errno));
    close_fds(f);
    return nullptr;
  }
  f->eof = static_cast<haddr_t>(st.st_size);
  f->dev = st.st_dev;
  f->ino = st.st_ino;
  f->journal = journal_path(name);
  f->writer = (flags & H5F_ACC_RDWR) != 0;
  if (f->writer) {
    const bool truncate = (flags & H5F_ACC_TRUNC) != 0;
    if (!open_writer_journal(*f, truncate)) {
      close_fds(f);
      return nullptr;
    }
    if (truncate && ftruncate(f->fd, 0) != 0) {
      push_error("journal_open", H5E_FILE, H5E_CANTOPENFILE, std::string("unable to truncate file: ") + std::strerror(errno));
      close_fds(f);
      return nullptr;
    }
    if (fstat(f->fd, &st) == 0) f->eof = static_cast<haddr_t>(st.st_size);  // the replay may extend it
  } else {
    open_reader_journal(*f);
  }
  return &f->pub;
}

JournalFile* self(H5FD_t* file) { return reinterpret_cast<JournalFile*>(file); }
const JournalFile* self(const H5FD_t* file) { return reinterpret_cast<const JournalFile*>(file); }

herr_t drv_close(H5FD_t* file) {
  JournalFile* f = self(file);
  herr_t ret = 0;
  if (f->fd >= 0 && close(f->fd) != 0) ret = -1;
  f->fd = -1;
  // Every write has returned: the file is complete and the journal is not needed.
  if (f->writer && f->jfd >= 0 && ret == 0 && !f->write_failed) unlink(f->journal.c_str());
  close_fds(f);
  if (ret < 0) push_error("journal_close", H5E_IO, H5E_CANTCLOSEFILE, "unable to close file");
  return ret;
}

int drv_cmp(const H5FD_t* a, const H5FD_t* b) {
  const JournalFile* x = self(a);
  const JournalFile* y = self(b);
  if (x->dev != y->dev) return x->dev < y->dev ? -1 : 1;
  if (x->ino != y->ino) return x->ino < y->ino ? -1 : 1;
  return 0;
}

herr_t drv_query(const H5FD_t* /*file*/, unsigned long* flags) {
  if (flags != nullptr)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_POSIX_COMPAT_HANDLE | H5FD_FEAT_SUPPORTS_SWMR_IO;
  return 0;
}

haddr_t drv_get_eoa(const H5FD_t* file, H5FD_mem_t) { return self(file)->eoa; }
herr_t drv_set_eoa(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
  self(file)->eoa = addr;
  return 0;
}
haddr_t drv_get_eof(const H5FD_t* file, H5FD_mem_t) { return self(file)->eof; }

herr_t drv_get_handle(H5FD_t* file, hid_t, void** handle) {
  if (handle == nullptr) return -1;
  *handle = &self(file)->fd;
  return 0;
}

herr_t drv_read(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  JournalFile* f = self(file);
  if (addr == HADDR_UNDEF || addr > kMaxAddr || size > kMaxAddr - addr) {
    push_error("journal_read", H5E_ARGS, H5E_OVERFLOW, "address overflow");
    return -1;
  }
  auto* p = static_cast<unsigned char*>(buf);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = pread(f->fd, p + done, size - done, static_cast<off_t>(addr + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      push_error("journal_read", H5E_IO, H5E_READERROR, std::string("file read failed: ") + std::strerror(errno));
      return -1;
    }
    if (n == 0) break;  // beyond the end of the file: zeros, as sec2
    done += static_cast<std::size_t>(n);
  }
  std::memset(p + done, 0, size - done);
  // A killed writer's complete records, in write order: what the file holds once replayed.
  for (const Record& r : f->overlay) {
    const haddr_t lo = std::max<haddr_t>(addr, r.addr);
    const haddr_t hi = std::min<haddr_t>(addr + size, r.addr + r.bytes.size());
    if (lo < hi) std::memcpy(p + (lo - addr), r.bytes.data() + (lo - r.addr), hi - lo);
  }
  return 0;
}

herr_t drv_write(H5FD_t* file, H5FD_mem_t type, hid_t, haddr_t addr, size_t size, const void* buf) {
  JournalFile* f = self(file);
  if (addr == HADDR_UNDEF || addr > kMaxAddr || size > kMaxAddr - addr) {
    push_error("journal_write", H5E_ARGS, H5E_OVERFLOW, "address overflow");
    return -1;
  }
  if (type != H5FD_MEM_DRAW && f->jfd >= 0) {
    // The record first, in one call; only once it is whole does the in-place write begin.
    RecordHeader r{kRecordMagic, record_crc(addr, size, buf), addr, size};
    iovec iov[2] = {{&r, sizeof r}, {const_cast<void*>(buf), size}};
    std::size_t left = sizeof r + size;
    off_t at = f->journal_end;
    int first = 0;
    while (left > 0) {
      const ssize_t n = pwritev(f->jfd, iov + first, 2 - first, at);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        f->write_failed = true;
        push_error("journal_write", H5E_IO, H5E_WRITEERROR, "cannot write the journal " + f->journal + ": " + std::strerror(errno));
        return -1;
      }
      left -= static_cast<std::size_t>(n);
      at += n;
      for (std::size_t k = static_cast<std::size_t>(n); k > 0 && first < 2;) {  // advance the iovecs
        const std::size_t take = std::min(k, iov[first].iov_len);
        iov[first].iov_base = static_cast<char*>(iov[first].iov_base) + take;
        iov[first].iov_len -= take;
        k -= take;
        if (iov[first].iov_len == 0) ++first;
      }
    }
    f->journal_end = at;
  }
  if (!write_all(f->fd, buf, size, static_cast<off_t>(addr))) {
    f->write_failed = true;
    push_error("journal_write", H5E_IO, H5E_WRITEERROR, std::string("file write failed: ") + std::strerror(errno));
    return -1;
  }
  f->eof = std::max<haddr_t>(f->eof, addr + size);
  return 0;
}

herr_t drv_flush(H5FD_t* file, hid_t, hbool_t) {
  // HDF5 flushes its caches through write() before it calls this: every record's in-place
  // write has returned, so the journal starts afresh.
  JournalFile* f = self(file);
  if (f->write_failed) return 0;  // the journal may be what repairs the failed write
  if (f->writer && f->jfd >= 0 && f->journal_end > static_cast<off_t>(sizeof(JournalHeader)) && !reset_journal(*f)) {
    push_error("journal_flush", H5E_IO, H5E_WRITEERROR, "cannot reset the journal " + f->journal + ": " + std::strerror(errno));
    return -1;
  }
  return 0;
}

herr_t drv_truncate(H5FD_t* file, hid_t, hbool_t) {
  // As sec2: the file's size becomes the end of allocation.
  JournalFile* f = self(file);
  if (!f->writer || f->eoa == f->eof) return 0;
  if (ftruncate(f->fd, static_cast<off_t>(f->eoa)) != 0) {
    push_error("journal_truncate", H5E_IO, H5E_SEEKERROR, std::string("unable to extend file properly: ") + std::strerror(errno));
    return -1;
  }
  f->eof = f->eoa;
  return 0;
}

herr_t drv_lock(H5FD_t* file, hbool_t rw) {
  // HDF5's own lock, on the file itself (as sec2; "unable to lock file" is what callers
  // match to say that another process has the file open).
  if (flock(self(file)->fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0 && errno != ENOSYS) {
    push_error("journal_lock", H5E_VFL, H5E_CANTLOCKFILE, std::string("unable to lock file, errno = ") +
                                                               std::to_string(errno) + ", error message = '" +
                                                               std::strerror(errno) + "'");
    return -1;
  }
  return 0;
}

herr_t drv_unlock(H5FD_t* file) {
  if (flock(self(file)->fd, LOCK_UN) != 0 && errno != ENOSYS) {
    push_error("journal_unlock", H5E_VFL, H5E_CANTUNLOCKFILE, "unable to unlock file");
    return -1;
  }
  return 0;
}

H5FD_class_t make_class() {
  H5FD_class_t c{};
  c.name = "jamlines_journal";
  c.maxaddr = kMaxAddr;
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = drv_open;
  c.close = drv_close;
  c.cmp = drv_cmp;
  c.query = drv_query;
  c.get_eoa = drv_get_eoa;
  c.set_eoa = drv_set_eoa;
  c.get_eof = drv_get_eof;
  c.get_handle = drv_get_handle;
  c.read = drv_read;
  c.write = drv_write;
  c.flush = drv_flush;
  c.truncate = drv_truncate;
  c.lock = drv_lock;
  c.unlock = drv_unlock;
  const H5FD_mem_t map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;
  std::copy(map, map + H5FD_MEM_NTYPES, c.fl_map);
  return c;
}

/// The driver's id, registered on first use (and again if HDF5 was closed since).
hid_t driver_id() {
  static const H5FD_class_t cls = make_class();
  static std::mutex m;
  static hid_t id = H5I_INVALID_HID;
  const std::lock_guard<std::mutex> lock(m);
  if (id < 0 || H5Iis_valid(id) <= 0) id = H5FDregister(&cls);
  return id;
}

}  // namespace

bool use_journal_driver(hid_t fapl) {
  const hid_t id = driver_id();
  return id >= 0 && H5Pset_driver(fapl, id, nullptr) >= 0;
}

std::string journal_path(const std::string& path) { return path + ".journal"; }

std::size_t orphan_journal_records(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return 0;
  const int jfd = open(journal_path(path).c_str(), O_RDONLY | O_CLOEXEC);
  if (jfd < 0) return 0;
  std::size_t n = 0;
  if (flock(jfd, LOCK_SH | LOCK_NB) == 0) n = read_records(jfd, st.st_dev, st.st_ino).size();
  close(jfd);
  return n;
}

}  // namespace jamlines::hdf5
