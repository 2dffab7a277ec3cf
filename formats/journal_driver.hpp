// journal_driver: an HDF5 file driver (POSIX I/O, like HDF5's sec2) that journals every
// metadata write, so that a SIGKILL of the writer cannot leave a torn metadata block.
//
// Why: HDF5's SWMR mode orders metadata writes so that the file is consistent between any
// two write calls, but a single write() is not atomic under SIGKILL. Linux checks for a
// fatal signal between the pages of a buffered write and returns early, so a block of
// more than one page can reach the file half new, half old. SWMR rewrites the chunk
// index's blocks in place on every append; the data block of the position index holding
// frames 7668-7923 (~4 KiB, 256 entries) was found so damaged after a kill, with its
// checksum failing, and those 53 complete frames were lost (tests/formats/test_h5md_kill).
//
// How (a redo log): before a metadata block is written in place, its address, size,
// bytes and a CRC-32 are appended to `<file>.journal`; the journal is cut back to its
// header whenever HDF5 flushes the file (every write before the flush has then returned),
// and removed on a clean close. After a kill, the journal's last record is either torn
// (its CRC fails, so its in-place write never began, and it is ignored) or complete (its
// in-place write may be torn, and the record repairs it):
//  - a writer that opens the file again replays the complete records into it;
//  - a reader overlays them on what it reads, without changing the file.
// The writer holds an exclusive flock on the journal; a reader overlays only when it gets
// a shared lock (the writer is gone) and keeps it while it reads, so a writer cannot
// resume under it. Raw data is not journaled: compressed chunks are written once into
// fresh space, and the uncompressed series rewrite their old rows with the same bytes
// (h5md_writer.cpp, point 3), so a torn raw write never changes published data.
// A journal whose header names another file (device, inode), e.g. left behind when
// reopen() renamed a truncated copy over the file, is ignored and discarded.
//
// What it does not cover: a power loss or a kernel crash (nothing is fsync'ed).
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <string>

namespace jamlines::hdf5 {

/// Selects the journaling driver on a file-access property list; false on failure.
bool use_journal_driver(hid_t fapl);

/// The journal beside an HDF5 file: `<path>.journal`.
std::string journal_path(const std::string& path);

/// The number of complete records in the journal of `path` that a killed writer left
/// (0 when there is none, when it belongs to another file, or while a writer holds it):
/// what a reader through this driver applies in memory and other HDF5 tools do not see.
std::size_t orphan_journal_records(const std::string& path);

}  // namespace jamlines::hdf5
