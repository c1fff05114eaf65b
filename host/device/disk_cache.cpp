#include "device/disk_cache.h"

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "util/atomic_file.h"

namespace ppmcl {

namespace fs = std::filesystem;

namespace {

constexpr uint64_t FnvOffset = 0xcbf29ce484222325ULL, FnvPrime = 0x100000001b3ULL;

uint64_t fnv1a(uint64_t hash, const unsigned char* bytes, size_t count) {
    for (size_t i = 0; i < count; ++i) hash = (hash ^ bytes[i]) * FnvPrime;
    return hash;
}

// An entry: magic, the key's length, the binary's length, a checksum of the lengths, the key
// and the binary, then the key, then the binary. The key inside catches an entry copied or
// renamed from another key; the checksum catches truncation and damage.
constexpr char Magic[8] = {'P', 'P', 'M', 'C', 'L', 'P', 'B', '1'};
constexpr size_t HeaderBytes = sizeof Magic + 3 * sizeof(uint64_t);

void putWord(std::vector<unsigned char>& out, uint64_t value) {
    for (int i = 0; i < 8; ++i) out.push_back((unsigned char)(value >> (8 * i)));
}

uint64_t getWord(const unsigned char* in) {
    uint64_t value = 0;
    for (int i = 0; i < 8; ++i) value |= uint64_t(in[i]) << (8 * i);
    return value;
}

uint64_t entryChecksum(uint64_t keyBytes, uint64_t binaryBytes, const unsigned char* key, const unsigned char* binary) {
    unsigned char lengths[16];
    for (int i = 0; i < 8; ++i) lengths[i] = (unsigned char)(keyBytes >> (8 * i)), lengths[8 + i] = (unsigned char)(binaryBytes >> (8 * i));
    uint64_t hash = fnv1a(FnvOffset, lengths, sizeof lengths);
    hash = fnv1a(hash, key, keyBytes);
    return fnv1a(hash, binary, binaryBytes);
}

std::vector<unsigned char> encodeEntry(const std::string& key, const std::vector<unsigned char>& binary) {
    const auto* keyText = reinterpret_cast<const unsigned char*>(key.data());
    std::vector<unsigned char> entry(Magic, Magic + sizeof Magic);
    putWord(entry, key.size());
    putWord(entry, binary.size());
    putWord(entry, entryChecksum(key.size(), binary.size(), keyText, binary.data()));
    entry.insert(entry.end(), key.begin(), key.end());
    entry.insert(entry.end(), binary.begin(), binary.end());
    return entry;
}

// The binary inside `entry`, or why there is none.
std::string decodeEntry(const std::vector<unsigned char>& entry, const std::string& key, std::vector<unsigned char>& binary) {
    if (entry.size() < HeaderBytes || std::memcmp(entry.data(), Magic, sizeof Magic) != 0)
        return "not a ppmcl program entry (" + std::to_string(entry.size()) + " bytes, no header)";
    uint64_t keyBytes = getWord(&entry[8]), binaryBytes = getWord(&entry[16]), checksum = getWord(&entry[24]);
    uint64_t available = entry.size() - HeaderBytes;
    if (keyBytes > available || binaryBytes > available - keyBytes || keyBytes + binaryBytes != available)
        return "truncated or padded: " + std::to_string(entry.size()) + " bytes where its header says " +
               std::to_string(HeaderBytes + keyBytes + binaryBytes);
    const unsigned char* keyText = &entry[HeaderBytes];
    if (entryChecksum(keyBytes, binaryBytes, keyText, keyText + keyBytes) != checksum) return "its checksum does not match";
    if (std::string(reinterpret_cast<const char*>(keyText), keyBytes) != key) return "it holds the program of another key";
    binary.assign(keyText + keyBytes, keyText + keyBytes + binaryBytes);
    return "";
}

fs::path programPath(const std::string& key) { return fs::path(cacheDirectory()) / "programs" / (key + ".bin"); }

// The one place an entry's bytes reach the disk.
void writeEntryFile(const fs::path& path, const std::vector<unsigned char>& bytes) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    try {
        writeFileAtomically(path.string(), std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    } catch (const OutputError&) {
        // A cache that cannot be written is only a lost optimisation; the program is built.
    }
}

} // namespace

std::string cacheDirectory() {
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    // A relative XDG_CACHE_HOME is ignored, as the XDG base directory spec says.
    fs::path base = xdg && *xdg && fs::path(xdg).is_absolute() ? fs::path(xdg) : fs::path(home ? home : "/tmp") / ".cache";
    return (base / "ppmcl").string();
}

std::string programCacheKey(const std::string& device, const std::string& driver, const std::string& options,
                            const std::string& source) {
    // Two independent 64-bit FNV-1a hashes: a collision would need both to agree.
    uint64_t a = FnvOffset, b = 0x84222325cbf29ce4ULL;
    for (const std::string* part : {&device, &driver, &options, &source}) {
        for (unsigned char c : *part) {
            a = (a ^ c) * FnvPrime;
            b = (b ^ c) * FnvPrime + 0x9e37;
        }
        a = (a ^ 0xff) * FnvPrime; // separator, so "ab"+"c" differs from "a"+"bc"
        b = (b ^ 0xff) * FnvPrime;
    }
    char text[40];
    std::snprintf(text, sizeof text, "%016llx%016llx", (unsigned long long)a, (unsigned long long)b);
    return text;
}

CachedProgram loadProgramBinary(const std::string& key) {
    CachedProgram found;
    fs::path path = programPath(key);
    found.path = path.string();
    std::error_code ec;
    fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) return found;
    if (!fs::is_regular_file(status)) {
        found.damage = "it is not a regular file";
    } else {
        std::vector<unsigned char> entry;
        try {
            std::ifstream in(path, std::ios::binary);
            entry.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
            if (!in.is_open() || in.bad()) found.damage = "it cannot be read";
        } catch (const std::exception& e) { // libstdc++ throws from a failed read(2)
            found.damage = std::string("it cannot be read (") + e.what() + ")";
        }
        std::vector<unsigned char> binary;
        if (found.damage.empty()) found.damage = decodeEntry(entry, key, binary);
        if (found.damage.empty()) found.binary = std::move(binary);
    }
    // A bad entry goes, so the rebuilt program can take its place (a directory included).
    if (!found.damage.empty()) fs::remove_all(path, ec);
    return found;
}

void storeProgramBinary(const std::string& key, const std::vector<unsigned char>& binary) {
    writeEntryFile(programPath(key), encodeEntry(key, binary));
}

} // namespace ppmcl
