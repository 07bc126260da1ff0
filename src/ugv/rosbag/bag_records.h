#pragma once
// The record structure of a ROS 1 bag (format 2.0), checked before ROS's bag
// library reads it: the library sizes its buffers from each record's header and
// data lengths and seeks to the positions the bag header and the chunk infos
// give, all trusted, so one changed byte could make it allocate gigabytes.
//
// A bag is the line "#ROSBAG V2.0\n" and records <header_len><header><data_len>
// <data>, a header being fields <len><name>=<value>. The check walks every
// record (and the records inside uncompressed chunks): each length must fit in
// what is left of the file (of the chunk), headers stay under 1 MiB, a chunk's
// uncompressed size is at most 256 MiB (and is its data length when it is not
// compressed), the bag header's index position and every chunk info's chunk
// position is the start of a record (a chunk), the counts of connection and
// chunk-info records after the index exist, and index entries point at records
// of their chunk. Reads only headers and uncompressed chunks: memory stays
// bounded by the largest chunk.

#include <string>

namespace ugv::rosbag_io {

/// Throws InputError "PATH: corrupt bag: ..." naming the byte offset of the first
/// record that breaks the structure, or "PATH: not a readable ROS 1 bag" for a file
/// that does not start with the format 2.0 line.
void CheckBagRecords(const std::string& path);

}  // namespace ugv::rosbag_io
