// Trivially copyable values and vectors of them, one after another in a byte string: what
// rank 0 broadcasts to the other processes of a distributed render (the scene, the HitPoints
// of an eye pass).
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace ppmcl {

class ByteWriter {
public:
    template <typename T>
    void value(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const unsigned char*>(&v);
        bytes.insert(bytes.end(), p, p + sizeof(T));
    }
    template <typename T>
    void vector(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        value(uint64_t(v.size()));
        const auto* p = reinterpret_cast<const unsigned char*>(v.data());
        bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
    }
    void string(const std::string& s) { vector(std::vector<char>(s.begin(), s.end())); }
    std::vector<unsigned char> bytes;
};

class ByteReader {
public:
    explicit ByteReader(const std::vector<unsigned char>& bytes) : bytes_(bytes) {}
    template <typename T>
    T value() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        take(&v, sizeof(T));
        return v;
    }
    template <typename T>
    std::vector<T> vector() {
        uint64_t count = value<uint64_t>();
        if (count > (bytes_.size() - offset_) / sizeof(T)) throw std::runtime_error("the broadcast data ends early");
        std::vector<T> v(count);
        take(v.data(), count * sizeof(T));
        return v;
    }
    std::string string() {
        std::vector<char> characters = vector<char>();
        return std::string(characters.begin(), characters.end());
    }

private:
    void take(void* out, size_t n) {
        if (n > bytes_.size() - offset_) throw std::runtime_error("the broadcast data ends early");
        if (n) std::memcpy(out, bytes_.data() + offset_, n);
        offset_ += n;
    }
    const std::vector<unsigned char>& bytes_;
    size_t offset_ = 0;
};

} // namespace ppmcl
