// layout_check.hpp: the pre-read check of a `.vdb` file, included by
// firehair_vdb.cpp inside its anonymous namespace (one translation unit;
// it uses that file's fail(), printable() and os_error()).
//
// Walks a file's layout before OpenVDB reads it, with every length, count
// and offset checked against the file: the header, the file metadata, each
// grid's descriptor and, for FloatGrid and Vec3fGrid (firehair's types),
// the whole grid as OpenVDB will read it: its metadata (each value's stored
// length against its type's; the delayed-load table's counts and blocks
// inside its stored length), its transform, its topology (root tiles and
// children, internal-node child and value masks, leaf masks) and every
// compressed value block (a raw block must be exactly the size the masks
// imply; a zip or blosc block must end inside the grid, and blosc's own
// header must give that size). OpenVDB checks none of these: a flipped mask
// bit makes it allocate nodes from garbage or overrun a buffer. From the
// walk it derives what the grid would take in memory (leaves, active tiles
// split into leaves as `fh_vdb_grid_info` does, and node tables) and
// refuses a grid or file over the budget the caller passes.
//
//   LayoutCheck layout;
//   layout.max_grid_bytes = 512 << 20;
//   layout.check("fire.0001.vdb"); // throws "truncated or corrupt: ..." or a budget message

// A file read shorter than its grid descriptors say, or with a descriptor
// that cannot be one: the message every such check gives.
[[noreturn]] void corrupt(const std::string &why) { fail("truncated or corrupt: " + why); }

struct LayoutCheck : openvdb::io::Archive {
    uint32_t first_compression = 0;
    // (grid name without its descriptor suffix, compression flags), in file order.
    std::vector<std::pair<std::string, uint32_t>> grid_compression;
    // What one grid, and all grids together, may take in memory once read.
    uint64_t max_grid_bytes = UINT64_MAX;
    uint64_t max_file_bytes = UINT64_MAX;

    void check(const std::string &path) {
        WindowBuf buf(path); // seeks within its window cost no system call
        std::istream is(&buf);
        is.seekg(0, std::ios_base::end);
        size_ = static_cast<int64_t>(is.tellg());
        end_ = size_;
        is.seekg(0, std::ios_base::beg);
        is.exceptions(std::ios_base::badbit | std::ios_base::failbit | std::ios_base::eofbit);
        const char *where = "its header";
        try {
            readHeader(is);
            setFormatVersion(is);
            setLibraryVersion(is);
            setDataCompression(is);
            first_compression = compression();
            where = "its metadata";
            skip_metadata(is, "the file");
            where = "its grid count";
            const int32_t count = read_pod<int32_t>(is);
            if (count < 0 || count > remaining(is))
                corrupt(std::to_string(count) + " grids cannot fit in the " + std::to_string(remaining(is)) +
                        " bytes left of " + std::to_string(size_));
            for (int32_t i = 0; i < count; ++i) {
                where = "a grid descriptor";
                read_grid_descriptor(is, i);
                if (!inputHasGridOffsets()) return; // a stream: grids follow in order, unindexed
            }
        } catch (const std::ios_base::failure &) {
            corrupt(std::string("the file ends inside ") + where + " (" + std::to_string(size_) + " bytes)");
        }
    }

  private:
    int64_t size_ = 0;
    int64_t end_ = 0; // where the part being walked ends (the file, or the grid)
    uint64_t file_claim_ = 0;

    // What the walk of one grid found.
    struct Grid {
        std::string name;
        size_t value_bytes = 4; // sizeof(ValueType)
        bool half = false;
        uint32_t flags = 0;
        uint64_t leaves = 0, tiles16 = 0, tiles32 = 0, tiles_root = 0, nodes16 = 0, nodes32 = 0;
        std::vector<std::array<uint64_t, 8>> leaf_masks; // in the order the buffers follow
    };

    int64_t remaining(std::istream &is) { return end_ - static_cast<int64_t>(is.tellg()); }

    template <typename T> T read_pod(std::istream &is) {
        T v{};
        is.read(reinterpret_cast<char *>(&v), sizeof v);
        return v;
    }

    // Skips `n` bytes of something that must end inside the part walked.
    void skip(std::istream &is, uint64_t n, const std::string &what) {
        const int64_t at = static_cast<int64_t>(is.tellg());
        if (n > static_cast<uint64_t>(std::max<int64_t>(remaining(is), 0)))
            corrupt(what + " at byte " + std::to_string(at) + " claims " + std::to_string(n) +
                    " bytes, past the end at byte " + std::to_string(end_));
        is.seekg(static_cast<std::streamoff>(n), std::ios_base::cur);
    }

    // A length-prefixed string no longer than the rest of the part or `max`.
    std::string read_string(std::istream &is, uint32_t max, const std::string &what) {
        const int64_t at = static_cast<int64_t>(is.tellg());
        const uint32_t n = read_pod<uint32_t>(is);
        if (n > max || int64_t(n) > remaining(is))
            corrupt(what + " at byte " + std::to_string(at) + " claims " + std::to_string(n) + " bytes");
        std::string s(n, '\0');
        if (n) is.read(&s[0], n);
        return s;
    }

    // A metadata table (OpenVDB's MetaMap layout): every value's stored
    // length must be its type's (OpenVDB reads sizeof(T) whatever the length
    // says and goes on from there). Returns the bool "is_saved_as_half_float"
    // (-1 when absent).
    int skip_metadata(std::istream &is, const std::string &owner) {
        const int32_t count = read_pod<int32_t>(is);
        if (count < 0 || int64_t(count) * 12 > remaining(is))
            corrupt(owner + ": " + std::to_string(count) + " metadata entries cannot fit in the " +
                    std::to_string(remaining(is)) + " bytes left before byte " + std::to_string(end_));
        int half = -1;
        for (int32_t i = 0; i < count; ++i) {
            const std::string name = read_string(is, 1 << 16, owner + ": a metadata name");
            const std::string type = read_string(is, 1 << 10, owner + ": a metadata type");
            const int64_t at = static_cast<int64_t>(is.tellg());
            const uint32_t n = read_pod<uint32_t>(is);
            const std::string entry = owner + ": metadata \"" + printable(name, 64) + "\" (" + printable(type, 32) + ")";
            if (type != "string" && type != "__delayedload" && openvdb::Metadata::isRegisteredType(type)) {
                const uint32_t want = openvdb::Metadata::createMetadata(type)->size();
                if (n != want)
                    corrupt(entry + " at byte " + std::to_string(at) + " holds " + std::to_string(n) +
                            " bytes, not " + std::to_string(want));
            }
            if (name == openvdb::GridBase::META_SAVE_HALF_FLOAT && type == "bool" && n == 1) {
                half = read_pod<uint8_t>(is) != 0;
                continue;
            }
            if (type == "__delayedload") {
                skip_delayed_load(is, n, entry + " at byte " + std::to_string(at));
                continue;
            }
            skip(is, n, entry);
        }
        return half;
    }

    // The "__delayedload" value (io/DelayedLoadMetadata.cc): a count, then
    // the leaves' compression codes (1 byte each) and compressed sizes (8
    // bytes each, or none), each raw or a blosc block holding exactly that
    // many bytes (or OpenVDB's 128-byte padding of a smaller buffer), all
    // inside the value's stored length `n`. OpenVDB reads what the count
    // says whatever `n` is, so a damaged count would have it allocate and
    // read on from the wrong place.
    void skip_delayed_load(std::istream &is, uint32_t n, const std::string &what) {
        const int64_t start = static_cast<int64_t>(is.tellg());
        skip(is, n, what);
        if (n == 0) return;
        is.seekg(start, std::ios_base::beg);
        const int64_t end = start + n;
        const auto left = [&] { return end - static_cast<int64_t>(is.tellg()); };
        const auto bad = [&](const std::string &why) { corrupt(what + ": " + why); };
        if (left() < 8) bad("too short for its count");
        const uint64_t count = read_pod<uint32_t>(is);
        for (uint64_t item : {uint64_t(1), uint64_t(8)}) {
            if (left() < 4) bad("truncated");
            const int64_t at = static_cast<int64_t>(is.tellg());
            const uint32_t bytes = read_pod<uint32_t>(is);
            if (item == 8 && bytes == std::numeric_limits<uint32_t>::max()) break;
            const uint64_t want = count * item;
            if (bytes == 0) {
                if (want > static_cast<uint64_t>(left()))
                    bad(std::to_string(count) + " leaves need " + std::to_string(want) + " bytes, " +
                        std::to_string(left()) + " are left");
                is.seekg(static_cast<std::streamoff>(want), std::ios_base::cur);
                continue;
            }
            if (bytes < 16 || int64_t(bytes) > left())
                bad("a blosc block of " + std::to_string(bytes) + " bytes at byte " + std::to_string(at));
            is.seekg(at + 4 + 4, std::ios_base::beg);
            const uint32_t nbytes = read_pod<uint32_t>(is);
            is.seekg(4, std::ios_base::cur);
            const uint32_t cbytes = read_pod<uint32_t>(is);
            if ((nbytes != want && !(want < 128 && nbytes == 128)) || cbytes != bytes)
                bad("a blosc block at byte " + std::to_string(at) + " holds " + std::to_string(nbytes) +
                    " bytes, not the " + std::to_string(want) + " of " + std::to_string(count) + " leaves");
            is.seekg(at + 4 + bytes, std::ios_base::beg);
        }
        is.seekg(end, std::ios_base::beg);
    }

    // A transform: the map's type and its fixed-size fields (math/Maps.h).
    void skip_transform(std::istream &is, const Grid &g) {
        const std::string what = "grid \"" + g.name + "\": its transform";
        const std::string map = read_string(is, 256, what);
        const std::map<std::string, uint64_t> bytes = {
            {"UniformScaleMap", 5 * 24}, {"ScaleMap", 5 * 24},          {"UniformScaleTranslateMap", 6 * 24},
            {"ScaleTranslateMap", 6 * 24}, {"TranslationMap", 24},      {"AffineMap", 128},
            {"UnitaryMap", 128},         {"NonlinearFrustumMap", 0},
        };
        const auto it = bytes.find(map);
        if (it == bytes.end()) corrupt(what + " has unknown type \"" + printable(map, 64) + "\"");
        if (map != "NonlinearFrustumMap") return skip(is, it->second, what);
        skip(is, 48 + 16, what); // box, taper, depth
        if (read_string(is, 256, what) != "AffineMap") corrupt(what + " (a frustum) lacks its affine map");
        skip(is, 128, what);
    }

    // One block of node values as io::readCompressedValues reads it.
    template <size_t WORDS>
    void skip_values(std::istream &is, const Grid &g, const uint64_t (&mask)[WORDS], uint64_t count,
                     const char *node) {
        const std::string what = "grid \"" + g.name + "\": the values of a " + node;
        const int64_t at = static_cast<int64_t>(is.tellg());
        const int8_t meta = read_pod<int8_t>(is);
        namespace io = openvdb::io;
        if (meta < io::NO_MASK_OR_INACTIVE_VALS || meta > io::NO_MASK_AND_ALL_VALS)
            corrupt(what + " at byte " + std::to_string(at) + " have unknown compression code " + std::to_string(meta));
        if (meta == io::NO_MASK_AND_ONE_INACTIVE_VAL || meta == io::MASK_AND_ONE_INACTIVE_VAL)
            skip(is, g.value_bytes, what);
        if (meta == io::MASK_AND_TWO_INACTIVE_VALS) skip(is, 2 * g.value_bytes, what);
        if (meta == io::MASK_AND_NO_INACTIVE_VALS || meta == io::MASK_AND_ONE_INACTIVE_VAL ||
            meta == io::MASK_AND_TWO_INACTIVE_VALS)
            skip(is, WORDS * 8, what); // the selection mask
        uint64_t n = count;
        if ((g.flags & io::COMPRESS_ACTIVE_MASK) && meta != io::NO_MASK_AND_ALL_VALS) {
            n = 0;
            for (uint64_t w : mask) n += static_cast<uint64_t>(__builtin_popcountll(w));
        }
        const uint64_t bytes = n * (g.half ? g.value_bytes / 2 : g.value_bytes);
        if (g.half && n == 0) return; // io::HalfReader reads nothing, not even a block size
        if (!(g.flags & (io::COMPRESS_BLOSC | io::COMPRESS_ZIP))) return skip(is, bytes, what);
        const int64_t block_at = static_cast<int64_t>(is.tellg());
        const int64_t size = read_pod<int64_t>(is);
        if (size <= 0) {
            if (static_cast<uint64_t>(-(size + 1)) + 1 != bytes)
                corrupt(what + " at byte " + std::to_string(block_at) + " are a raw block of " +
                        std::to_string(size == INT64_MIN ? 0 : -size) + " bytes, not the " + std::to_string(bytes) +
                        " its masks give");
            return skip(is, bytes, what);
        }
        if (g.flags & io::COMPRESS_BLOSC) {
            // Blosc's header: version, versionlz, flags, typesize, nbytes, blocksize, cbytes.
            if (size < 16) corrupt(what + " at byte " + std::to_string(block_at) + " are a blosc block of " + std::to_string(size) + " bytes");
            skip(is, size, what); // in range: come back for the header
            is.seekg(block_at + 8 + 4, std::ios_base::beg);
            const uint32_t nbytes = read_pod<uint32_t>(is);
            is.seekg(4, std::ios_base::cur);
            const uint32_t cbytes = read_pod<uint32_t>(is);
            // OpenVDB may pad a buffer of 48 to 127 bytes by 128 before compressing it.
            const uint64_t padded = bytes >= 48 && bytes < 128 ? bytes + 128 : bytes;
            if ((nbytes != bytes && nbytes != padded) || cbytes != static_cast<uint64_t>(size))
                corrupt(what + " at byte " + std::to_string(block_at) + " are a blosc block of " + std::to_string(cbytes) +
                        " bytes holding " + std::to_string(nbytes) + ", not " + std::to_string(size) + " holding " +
                        std::to_string(bytes));
            is.seekg(block_at + 8 + size, std::ios_base::beg);
            return;
        }
        skip(is, static_cast<uint64_t>(size), what);
    }

    template <size_t WORDS> void read_mask(std::istream &is, uint64_t (&mask)[WORDS]) {
        is.read(reinterpret_cast<char *>(mask), sizeof mask);
    }

    // An internal node's topology (tree/InternalNode.h): child mask, value
    // mask, its values, then its children. LOG2 is 5 or 4.
    template <int LOG2> void walk_internal(std::istream &is, Grid &g) {
        constexpr size_t VALUES = size_t(1) << (3 * LOG2), WORDS = VALUES / 64;
        uint64_t child[WORDS], value[WORDS];
        read_mask(is, child);
        read_mask(is, value);
        skip_values(is, g, value, VALUES, LOG2 == 5 ? "32^3 node" : "16^3 node");
        uint64_t children = 0, tiles = 0;
        for (size_t w = 0; w < WORDS; ++w) {
            children += static_cast<uint64_t>(__builtin_popcountll(child[w]));
            tiles += static_cast<uint64_t>(__builtin_popcountll(value[w] & ~child[w]));
        }
        // Each child's topology takes at least its masks: more children than
        // the rest of the grid can hold is a corrupt mask, not a big grid.
        const uint64_t least = LOG2 == 5 ? 2 * 512 + 1 : 64 + 64 + 1;
        if (children * least > static_cast<uint64_t>(std::max<int64_t>(remaining(is), 0)))
            corrupt("grid \"" + g.name + "\": a " + (LOG2 == 5 ? "32^3" : "16^3") + " node claims " +
                    std::to_string(children) + " children, more than the " + std::to_string(remaining(is)) +
                    " bytes left of the grid can hold");
        if (LOG2 == 5) {
            ++g.nodes32;
            g.tiles32 += tiles;
        } else {
            ++g.nodes16;
            g.tiles16 += tiles;
        }
        for (size_t w = 0; w < WORDS; ++w)
            for (uint64_t bits = child[w]; bits; bits &= bits - 1) {
                if constexpr (LOG2 == 5) {
                    walk_internal<4>(is, g);
                } else {
                    std::array<uint64_t, 8> leaf{};
                    is.read(reinterpret_cast<char *>(leaf.data()), 64);
                    g.leaf_masks.push_back(leaf);
                    ++g.leaves;
                }
            }
    }

    // Bytes the grid takes once read: every leaf and every node table,
    // active tiles split as reading does (a 16^3 node's tile is one leaf, a
    // 32^3 node's a 16^3 node of 4096 leaves, a root tile a 32^3 node of
    // 2^27 leaves). Sets `leaves` to the leaf count.
    static uint64_t claim(const Grid &g, uint64_t &leaves) {
        const double slot = double(std::max<size_t>(g.value_bytes, 8));
        const double n = double(g.leaves) + double(g.tiles16) + 4096.0 * double(g.tiles32) +
                         double(uint64_t(1) << 27) * double(g.tiles_root);
        const double n16 = double(g.nodes16) + double(g.tiles32) + 32768.0 * double(g.tiles_root);
        const double n32 = double(g.nodes32) + double(g.tiles_root);
        const double bytes = n * (512.0 * double(g.value_bytes) + 96) + n16 * (4096.0 * slot + 1024) +
                             n32 * (32768.0 * slot + 8192);
        leaves = n >= 1.8e19 ? UINT64_MAX : static_cast<uint64_t>(n);
        return bytes >= 1.8e19 ? UINT64_MAX : static_cast<uint64_t>(bytes);
    }

    // A FloatGrid's or Vec3fGrid's metadata, transform, topology and buffers.
    void walk_grid(std::istream &is, Grid &g, int64_t block_pos) {
        const int half = skip_metadata(is, "grid \"" + g.name + "\"");
        if (half >= 0 && bool(half) != g.half)
            corrupt("grid \"" + g.name + "\": its metadata and its descriptor disagree on half floats");
        skip_transform(is, g);
        read_pod<int32_t>(is); // the tree's buffer count (OpenVDB only warns if not 1)
        skip(is, g.value_bytes, "grid \"" + g.name + "\": its background");
        const uint32_t tiles = read_pod<uint32_t>(is), children = read_pod<uint32_t>(is);
        const uint64_t tile_bytes = 12 + g.value_bytes + 1, child_bytes = 12 + 2 * 4096 + 1;
        if (tiles * tile_bytes + children * child_bytes > static_cast<uint64_t>(std::max<int64_t>(remaining(is), 0)))
            corrupt("grid \"" + g.name + "\": its root claims " + std::to_string(tiles) + " tiles and " +
                    std::to_string(children) + " children, more than the " + std::to_string(remaining(is)) +
                    " bytes left of the grid can hold");
        std::set<std::array<int32_t, 3>> origins;
        auto origin = [&](const char *what) {
            std::array<int32_t, 3> o{};
            is.read(reinterpret_cast<char *>(o.data()), 12);
            for (int32_t c : o)
                if ((c & 4095) != 0 || c > INT32_MAX - 4095)
                    corrupt("grid \"" + g.name + "\": a root " + what + " has origin " + std::to_string(o[0]) + ", " +
                            std::to_string(o[1]) + ", " + std::to_string(o[2]) + ", not a multiple of 4096");
            if (!origins.insert(o).second)
                corrupt("grid \"" + g.name + "\": two root nodes at " + std::to_string(o[0]) + ", " +
                        std::to_string(o[1]) + ", " + std::to_string(o[2]));
            return o;
        };
        for (uint32_t i = 0; i < tiles; ++i) {
            origin("tile");
            skip(is, g.value_bytes, "grid \"" + g.name + "\": a root tile");
            g.tiles_root += read_pod<uint8_t>(is) != 0;
        }
        // Buffers follow the root's children in coordinate order (its std::map).
        std::vector<std::pair<std::array<int32_t, 3>, std::vector<std::array<uint64_t, 8>>>> order;
        for (uint32_t i = 0; i < children; ++i) {
            const auto o = origin("child");
            walk_internal<5>(is, g);
            order.emplace_back(o, std::move(g.leaf_masks));
            g.leaf_masks.clear();
        }
        check_budget(g);
        const int64_t at = static_cast<int64_t>(is.tellg());
        if (block_pos != 0 && at != block_pos)
            corrupt("grid \"" + g.name + "\": its topology ends at byte " + std::to_string(at) +
                    ", its descriptor says " + std::to_string(block_pos));
        std::sort(order.begin(), order.end(), [](const auto &a, const auto &b) { return a.first < b.first; });
        for (const auto &child : order)
            for (const auto &m : child.second) {
                // OpenVDB seeks over this copy of the mask or loads it over
                // the topology's, depending on the stream: they must agree.
                const int64_t mask_at = static_cast<int64_t>(is.tellg());
                std::array<uint64_t, 8> again{};
                skip(is, 64, "grid \"" + g.name + "\": a leaf's mask");
                is.seekg(mask_at, std::ios_base::beg);
                is.read(reinterpret_cast<char *>(again.data()), 64);
                if (again != m)
                    corrupt("grid \"" + g.name + "\": the leaf at byte " + std::to_string(mask_at) +
                            " has a mask unlike its topology's");
                uint64_t words[8];
                std::copy(m.begin(), m.end(), words);
                skip_values(is, g, words, 512, "leaf");
            }
    }

    void check_budget(const Grid &g) {
        uint64_t leaves = 0;
        const uint64_t bytes = claim(g, leaves);
        const std::string what = "grid \"" + g.name + "\" would take " + std::to_string(bytes) + " bytes in memory (" +
                                 std::to_string(leaves) + " leaves of 8^3 " + std::to_string(g.value_bytes) +
                                 "-byte values, active tiles included)";
        if (bytes > max_grid_bytes)
            fail(what + ", over the reader's budget of " + std::to_string(max_grid_bytes) + " bytes a grid");
        file_claim_ = bytes > UINT64_MAX - file_claim_ ? UINT64_MAX : file_claim_ + bytes;
        if (file_claim_ > max_file_bytes)
            fail(what + ", bringing the file to " + std::to_string(file_claim_) + " bytes, over the reader's budget of " +
                 std::to_string(max_file_bytes) + " bytes a file");
    }

    void read_grid_descriptor(std::istream &is, int32_t index) {
        const std::string unique = read_string(is, 1 << 16, "a grid name");
        const std::string name = printable(unique, 64);
        std::string type = read_string(is, 1 << 10, "a grid type");
        if (fileVersion() >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING)
            read_string(is, 1 << 16, "an instance parent name");
        const std::string half = "_HalfFloat"; // io::GridDescriptor's suffix
        const bool is_half = type.size() > half.size() && type.compare(type.size() - half.size(), half.size(), half) == 0;
        if (is_half) type.resize(type.size() - half.size());
        if (!GridBase::isRegistered(type))
            corrupt("grid " + std::to_string(index) + " (\"" + name + "\") has unknown type \"" +
                    printable(type, 64) + "\"");
        if (!inputHasGridOffsets()) return;
        const int64_t grid_pos = read_pod<int64_t>(is);
        const int64_t block_pos = read_pod<int64_t>(is);
        const int64_t end_pos = read_pod<int64_t>(is);
        const int64_t here = static_cast<int64_t>(is.tellg());
        const bool ordered = grid_pos == here && end_pos >= grid_pos &&
                             (block_pos == 0 || (block_pos >= grid_pos && block_pos <= end_pos));
        if (!ordered)
            corrupt("grid \"" + name + "\" has offsets " + std::to_string(grid_pos) + ", " +
                    std::to_string(block_pos) + ", " + std::to_string(end_pos) + " after its descriptor at byte " +
                    std::to_string(here));
        if (end_pos > size_)
            corrupt("grid \"" + name + "\" ends at byte " + std::to_string(end_pos) + " but the file has " +
                    std::to_string(size_) + " bytes");
        readGridCompression(is);
        const uint32_t flags = openvdb::io::getDataCompression(is);
        if (index == 0) first_compression = flags;
        grid_compression.emplace_back(openvdb::io::GridDescriptor::stripSuffix(unique), flags);
        const bool ours = type == FloatGrid::gridType() || type == Vec3fGrid::gridType();
        if (ours && fileVersion() >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) {
            Grid g;
            g.name = name;
            g.value_bytes = type == FloatGrid::gridType() ? 4 : 12;
            g.half = is_half;
            g.flags = flags;
            end_ = end_pos;
            walk_grid(is, g, block_pos);
            end_ = size_;
        }
        is.seekg(end_pos, std::ios_base::beg);
    }
};
