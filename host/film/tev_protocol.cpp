#include "film/tev_protocol.h"

#include <algorithm>
#include <cstring>
#include <type_traits>

namespace ppmcl {

// tev reads little-endian; the packets are built by copying host values.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "tev packets are written as little-endian host values");

namespace {

// Appends values in tev's wire format. The length field is written last (finish), once the
// size is known.
class PacketWriter {
public:
    explicit PacketWriter(TevPacketType type) {
        add(uint32_t(0));
        add(uint8_t(type));
    }
    template <typename T> void add(T value) {
        static_assert(std::is_trivially_copyable_v<T>);
        size_t at = bytes_.size();
        bytes_.resize(at + sizeof(T));
        std::memcpy(bytes_.data() + at, &value, sizeof(T));
    }
    void add(bool value) { add(uint8_t(value ? 1 : 0)); }
    void add(const std::string& text) {
        bytes_.insert(bytes_.end(), text.begin(), text.end());
        bytes_.push_back(0);
    }
    TevPacket finish() {
        uint32_t size = uint32_t(bytes_.size());
        std::memcpy(bytes_.data(), &size, sizeof size);
        return std::move(bytes_);
    }
    void reserve(size_t bytes) { bytes_.reserve(bytes); }

private:
    TevPacket bytes_;
};

const std::string kChannelNames[3] = {"R", "G", "B"};

} // namespace

TevPacket tevCreateImagePacket(const std::string& name, int width, int height, bool grabFocus) {
    PacketWriter packet(TevPacketType::CreateImage);
    packet.add(grabFocus);
    packet.add(name);
    packet.add(int32_t(width));
    packet.add(int32_t(height));
    packet.add(int32_t(3));
    for (const std::string& channel : kChannelNames) packet.add(channel);
    return packet.finish();
}

TevPacket tevUpdateImagePacket(const std::string& name, const Image& image, int x, int y, int width, int height) {
    PacketWriter packet(TevPacketType::UpdateImageV3);
    packet.reserve(64 + name.size() + size_t(width) * height * 3 * sizeof(float));
    packet.add(false); // an update does not take the focus from the image the user looks at
    packet.add(name);
    packet.add(int32_t(3));
    for (const std::string& channel : kChannelNames) packet.add(channel);
    packet.add(int32_t(x));
    packet.add(int32_t(y));
    packet.add(int32_t(width));
    packet.add(int32_t(height));
    // The rectangle's pixels follow packed row by row as RGB triples: channel c of pixel i
    // is float 3 i + c.
    for (int64_t channel = 0; channel < 3; ++channel) packet.add(channel);
    for (int channel = 0; channel < 3; ++channel) packet.add(int64_t(3));
    for (int row = y; row < y + height; ++row)
        for (int column = x; column < x + width; ++column) {
            const float* rgb = image.pixel(column, row);
            for (int channel = 0; channel < 3; ++channel) packet.add(rgb[channel]);
        }
    return packet.finish();
}

std::vector<TevPacket> tevUpdateImagePackets(const std::string& name, const Image& image) {
    std::vector<TevPacket> packets;
    for (int y = 0; y < image.height; y += kTevTileSize)
        for (int x = 0; x < image.width; x += kTevTileSize)
            packets.push_back(tevUpdateImagePacket(name, image, x, y, std::min(kTevTileSize, image.width - x),
                                                   std::min(kTevTileSize, image.height - y)));
    return packets;
}

} // namespace ppmcl
