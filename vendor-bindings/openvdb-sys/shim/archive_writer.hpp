// archive_writer.hpp: the checked `.vdb` writer, included by firehair_vdb.cpp
// inside its anonymous namespace (one translation unit; it uses that file's
// fail() and os_error()).
//
// Writes a file in OpenVDB 10's layout with two differences from
// io::File::write: every write, seek and the close are checked
// (CheckedFileBuf remembers the OS error of the first failure, so a full disk
// is an error naming the reason, never a short file that looks written), and
// each grid is stored with exactly the compression flags asked for (OpenVDB's
// Archive::setGridCompression drops zip for fog volumes and level sets).
//
//   openvdb::GridCPtrVec grids = {density, vel};
//   CheckedWriter().write_file("fire.0001.vdb.tmp", grids, file_meta,
//                              openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);

// A stream buffer over a POSIX file that remembers the OS error of the first
// failed write, seek or close. std::ofstream (what io::File::write uses)
// reports none of them unless asked, and then without the reason, so a full
// disk used to leave a short file that looked written.
class CheckedFileBuf : public std::streambuf {
  public:
    explicit CheckedFileBuf(const char *path) : buf_(1 << 20) {
        fd_ = ::open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd_ < 0) fail("cannot create the file: " + os_error(errno));
        setp(buf_.data(), buf_.data() + buf_.size());
    }
    CheckedFileBuf(const CheckedFileBuf &) = delete;
    CheckedFileBuf &operator=(const CheckedFileBuf &) = delete;
    ~CheckedFileBuf() override {
        if (fd_ >= 0) ::close(fd_);
    }

    // Writes what is buffered and closes the file; throws on any failure.
    void finish() {
        if (!drain()) fail(why());
        const int fd = fd_;
        fd_ = -1;
        if (::close(fd) != 0) {
            error_ = errno;
            fail("cannot close the file: " + os_error(error_));
        }
    }

    // The first OS error, as text ("" if none).
    std::string why() const { return error_ ? os_error(error_) : std::string(); }

  protected:
    int_type overflow(int_type c) override {
        if (!drain()) return traits_type::eof();
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }

    int sync() override { return drain() ? 0 : -1; }

    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        if (!drain()) return pos_type(off_type(-1));
        const int whence = dir == std::ios_base::beg ? SEEK_SET : dir == std::ios_base::cur ? SEEK_CUR : SEEK_END;
        const off_t at = ::lseek(fd_, off, whence);
        if (at < 0) {
            error_ = errno;
            return pos_type(off_type(-1));
        }
        return pos_type(off_type(at));
    }

    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }

  private:
    // Writes the buffer out, all of it; false (and the error kept) if the OS refuses.
    bool drain() {
        if (error_) return false;
        const char *p = pbase();
        while (p < pptr()) {
            const ssize_t n = ::write(fd_, p, static_cast<size_t>(pptr() - p));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                error_ = n < 0 ? errno : EIO;
                return false;
            }
            p += n;
        }
        setp(buf_.data(), buf_.data() + buf_.size());
        return true;
    }

    std::vector<char> buf_;
    int fd_ = -1;
    int error_ = 0;
};

// The delayed-load table OpenVDB 10 stores with a grid (one mask-compression
// code per leaf and, when zip or blosc is on, each leaf's compressed size
// plus its 8-byte length prefix), computed for the flags the grid is really
// written with.
template <typename GridT>
void fill_delayed_load(const GridT &grid, uint32_t flags, openvdb::io::DelayedLoadMetadata &out) {
    using TreeT = typename GridT::TreeType;
    using LeafT = typename TreeT::LeafNodeType;
    using MaskT = typename LeafT::NodeMaskType;
    const TreeT &tree = grid.constTree();
    const size_t leaves = tree.leafCount();
    if (leaves == 0) return;
    const bool sized = (flags & (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ZIP)) != 0;
    out.resizeMask(leaves);
    if (sized) out.resizeCompressedSize(leaves);
    const auto background = tree.background();
    const bool half = grid.saveFloatAsHalf();
    openvdb::tree::LeafManager<const TreeT> manager(tree);
    manager.foreach([&](const LeafT &leaf, size_t i) {
        const openvdb::io::MaskCompress<typename TreeT::ValueType, MaskT> code(
            leaf.valueMask(), MaskT(), leaf.buffer().data(), background);
        out.setMask(i, code.metadata);
        if (sized) {
            const size_t bytes = openvdb::io::writeCompressedValuesSize(
                leaf.buffer().data(), LeafT::SIZE, leaf.valueMask(), code.metadata, half, flags);
            out.setCompressedSize(i, static_cast<int64_t>(bytes + 8));
        }
    });
}

// Writes the file as io::File::write does, with two differences: every
// write, seek and the close are checked (CheckedFileBuf), and each grid is
// stored with exactly the compression asked for. OpenVDB's own writer
// (Archive::setGridCompression) silently drops COMPRESS_ZIP for fog volumes
// and level sets, so `zip` left density, flame, fuel and heat uncompressed;
// its reader takes the flags stored with each grid, so a zipped fog volume
// reads back like any other grid. The layout is OpenVDB 10's: header, file
// metadata, grid count, then per grid its descriptor (name, type, offsets),
// compression flags, metadata (with the statistics and the delayed-load
// table OpenVDB adds), transform, topology and leaf buffers. Grids sharing
// a tree are written in full (firehair never shares one).
struct CheckedWriter : openvdb::io::Archive {
    void write_file(const char *path, const openvdb::GridCPtrVec &grids, const openvdb::MetaMap &meta,
                    uint32_t compression) {
        setCompression(compression);
        CheckedFileBuf buf(path);
        std::ostream os(&buf);
        os.exceptions(std::ios_base::badbit | std::ios_base::failbit);
        try {
            write_archive(os, grids, meta, compression);
            os.flush();
        } catch (const std::ios_base::failure &) {
            const std::string why = buf.why();
            fail(why.empty() ? std::string("the output stream failed") : why);
        }
        buf.finish();
    }

  private:
    void write_archive(std::ostream &os, const openvdb::GridCPtrVec &grids, const openvdb::MetaMap &meta,
                       uint32_t compression) const {
        namespace io = openvdb::io;
        io::StreamMetadata::Ptr file_meta = std::make_shared<io::StreamMetadata>();
        io::setStreamMetadataPtr(os, file_meta, /*transfer=*/false);
        io::setDataCompression(os, compression);
        io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
        writeHeader(os, /*seekable=*/true);
        meta.writeMeta(os);
        std::map<std::string, int> uses;
        int32_t count = 0;
        for (const auto &g : grids) {
            if (!g) continue;
            ++count;
            ++uses[g->getName()];
        }
        os.write(reinterpret_cast<const char *>(&count), sizeof count);
        // Descriptor names are unique: an empty or repeated name gets
        // OpenVDB's numbered suffix, as its writer gives it.
        std::set<std::string> taken;
        for (const auto &g : grids) {
            if (!g) continue;
            const std::string &base = g->getName();
            std::string name = (base.empty() || uses[base] > 1) ? io::GridDescriptor::addSuffix(base, 0) : base;
            for (int n = 1; taken.count(name); ++n) name = io::GridDescriptor::addSuffix(base, n);
            taken.insert(name);
            io::GridDescriptor gd(name, g->type(), g->saveFloatAsHalf());
            write_grid(os, gd, *g, compression);
            io::setStreamMetadataPtr(os, file_meta, /*transfer=*/false);
            io::setDataCompression(os, compression);
        }
    }

    void write_grid(std::ostream &os, openvdb::io::GridDescriptor &gd, const GridBase &grid,
                    uint32_t flags) const {
        namespace io = openvdb::io;
        // The grid's own stream metadata (half floats, its metadata), a
        // copy of the file's; the caller restores the file's afterwards.
        io::StreamMetadata::Ptr grid_meta =
            std::make_shared<io::StreamMetadata>(*io::getStreamMetadataPtr(os));
        grid_meta->setHalfFloat(grid.saveFloatAsHalf());
        grid_meta->gridMetadata() = static_cast<const openvdb::MetaMap &>(grid);
        io::setStreamMetadataPtr(os, grid_meta, /*transfer=*/false);

        gd.writeHeader(os);
        const std::streamoff offsets_at = os.tellp();
        gd.writeStreamPos(os); // placeholder offsets, rewritten below
        gd.setGridPos(os.tellp());
        io::setDataCompression(os, flags); // what the leaf writers read
        os.write(reinterpret_cast<const char *>(&flags), sizeof flags);

        // A shallow copy carries the metadata OpenVDB adds on writing.
        GridBase::Ptr copy = openvdb::ConstPtrCast<GridBase>(grid.copyGrid());
        auto delayed = std::make_shared<io::DelayedLoadMetadata>();
        if (grid.isType<FloatGrid>()) fill_delayed_load(static_cast<const FloatGrid &>(grid), flags, *delayed);
        else if (grid.isType<Vec3fGrid>()) fill_delayed_load(static_cast<const Vec3fGrid &>(grid), flags, *delayed);
        if (grid.isType<FloatGrid>() || grid.isType<Vec3fGrid>())
            copy->insertMeta(GridBase::META_FILE_DELAYED_LOAD, *delayed);
        if (io::getWriteGridStatsMetadata(os)) {
            copy->addStatsMetadata();
            copy->insertMeta(GridBase::META_FILE_COMPRESSION,
                             openvdb::StringMetadata(io::compressionToString(flags)));
        }
        copy->writeMeta(os);
        grid.writeTransform(os);
        grid.writeTopology(os);
        gd.setBlockPos(os.tellp());
        grid.writeBuffers(os);
        gd.setEndPos(os.tellp());
        os.seekp(offsets_at, std::ios_base::beg);
        gd.writeStreamPos(os);
        gd.seekToEnd(os);
    }
};
