// The packets of tev's IPC protocol (the image viewer's TCP interface, which pbrt-v4's
// --display-server speaks) that ppmcl sends: create an image, then update rectangles of it.
// Every packet starts with its own length (uint32, counting itself), then a one-byte type;
// integers and floats are little-endian, strings end with a NUL, bools are one byte.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "film/image.h"

namespace ppmcl {

using TevPacket = std::vector<uint8_t>;

// tev's packet types (its IpcPacket::EType) that ppmcl uses. UpdateImageV3 carries every
// channel of a rectangle in one packet, each with an offset and a stride into the floats, so
// interleaved RGB goes as it is: one packet per tile rather than one per tile and channel.
// tev reads it from version 1.18 (2021) on.
enum class TevPacketType : uint8_t { CreateImage = 4, UpdateImageV3 = 6 };

// Tiles, not whole images: a packet's length is a uint32, and tev reads each connection
// through a 1 MiB buffer that it grows to the largest packet seen (and keeps). A 128 x 128 RGB
// float tile is 192 KiB whatever the image size; it is the tile pbrt-v4 sends, too.
constexpr int kTevTileSize = 128;

// An image `name` of width x height with channels R, G, B, all zero until updated.
// `grabFocus` makes tev show it.
TevPacket tevCreateImagePacket(const std::string& name, int width, int height, bool grabFocus);

// The pixels of `image` in [x, x + width) x [y, y + height), as channels R, G, B.
TevPacket tevUpdateImagePacket(const std::string& name, const Image& image, int x, int y, int width, int height);

// The whole of `image` as update packets, one per tile (row by row, the last in a row or
// column narrower where the size is not a multiple of kTevTileSize).
std::vector<TevPacket> tevUpdateImagePackets(const std::string& name, const Image& image);

} // namespace ppmcl
