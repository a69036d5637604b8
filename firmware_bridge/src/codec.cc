#include "capsule/firmware_bridge/codec.h"

#include <algorithm>
#include <cstring>
#include <sstream>

namespace capsule::firmware_bridge {

uint8_t Frame::link_id() const {
  return is_signed() ? raw[raw_length - kSignatureLength] : 0;
}

uint64_t Frame::signing_timestamp() const {
  if (!is_signed()) return 0;
  uint64_t t = 0;
  const uint8_t* p = raw.data() + raw_length - kSignatureLength + 1;
  for (int i = 0; i < 6; ++i) t |= static_cast<uint64_t>(p[i]) << (8 * i);
  return t;
}

size_t Encoder::EncodeRaw(uint32_t message_id, uint8_t crc_extra, const uint8_t* payload,
                          uint8_t length, uint8_t* out) {
  out[0] = kMagicV2;
  out[1] = length;
  out[2] = signer_ ? kIncompatSigned : 0;
  out[3] = 0;
  out[4] = seq_++;
  out[5] = system_id_;
  out[6] = component_id_;
  out[7] = static_cast<uint8_t>(message_id);
  out[8] = static_cast<uint8_t>(message_id >> 8);
  out[9] = static_cast<uint8_t>(message_id >> 16);
  std::memcpy(out + kHeaderLengthV2, payload, length);
  size_t n = kHeaderLengthV2 + length;
  uint16_t crc = CrcAccumulate(out + 1, n - 1, kCrcInit);
  crc = CrcAccumulate(crc_extra, crc);
  out[n++] = static_cast<uint8_t>(crc);
  out[n++] = static_cast<uint8_t>(crc >> 8);
  if (signer_) {
    const uint64_t timestamp = signer_->NextTimestamp();
    const auto sig = ComputeSignature(signer_->key(), out, n, signer_->link_id(), timestamp);
    out[n++] = signer_->link_id();
    for (int i = 0; i < 6; ++i) out[n++] = static_cast<uint8_t>(timestamp >> (8 * i));
    for (uint8_t b : sig) out[n++] = b;
  }
  return n;
}

std::vector<uint8_t> Encoder::EncodeRawV1(uint8_t message_id, uint8_t crc_extra,
                                          const uint8_t* payload, uint8_t length) {
  std::vector<uint8_t> out(kHeaderLengthV1 + length + 2);
  out[0] = kMagicV1;
  out[1] = length;
  out[2] = seq_++;
  out[3] = system_id_;
  out[4] = component_id_;
  out[5] = message_id;
  std::memcpy(out.data() + kHeaderLengthV1, payload, length);
  uint16_t crc = CrcAccumulate(out.data() + 1, kHeaderLengthV1 - 1 + length, kCrcInit);
  crc = CrcAccumulate(crc_extra, crc);
  out[kHeaderLengthV1 + length] = static_cast<uint8_t>(crc);
  out[kHeaderLengthV1 + length + 1] = static_cast<uint8_t>(crc >> 8);
  return out;
}

std::string ParserStats::Summary() const {
  std::ostringstream s;
  s << frames << " frames (" << unknown_messages << " unknown), " << bytes << " bytes, "
    << skipped_bytes << " skipped, " << crc_errors << " bad checksums, " << unsupported_flags
    << " unsupported flags, " << unsigned_rejected << " unsigned rejected, " << bad_signatures
    << " bad signatures, " << replays << " replays, " << lost << " lost, " << duplicates
    << " duplicates, " << reordered << " reordered";
  return s.str();
}

void Parser::Push(const uint8_t* data, size_t length) {
  if (start_ > 0 && (start_ == buffer_.size() || start_ > 4096)) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    std::vector<size_t> kept;
    for (size_t b : boundaries_) {
      if (b > start_) kept.push_back(b - start_);
    }
    boundaries_.swap(kept);
    start_ = 0;
  }
  buffer_.insert(buffer_.end(), data, data + length);
  stats_.bytes += length;
}

void Parser::MarkBoundary() {
  if (boundaries_.size() > 64) boundaries_.erase(boundaries_.begin());
  boundaries_.push_back(buffer_.size());
}

bool Parser::AtBoundary(size_t position) const {
  return std::find(boundaries_.begin(), boundaries_.end(), position) != boundaries_.end();
}

void Parser::TrackSequence(const Frame& f) {
  const uint16_t source = static_cast<uint16_t>(f.system_id << 8 | f.component_id);
  auto it = last_seq_.find(source);
  if (it == last_seq_.end()) {
    last_seq_.emplace(source, f.seq);
    return;
  }
  const uint8_t diff = static_cast<uint8_t>(f.seq - it->second);
  if (diff == 0) {
    ++stats_.duplicates;
  } else if (diff < 128) {
    stats_.lost += diff - 1;
    it->second = f.seq;
  } else {
    ++stats_.reordered;
  }
}

bool Parser::Next(Frame* frame) {
  while (true) {
    const uint8_t* b = buffer_.data() + start_;
    const size_t available = buffer_.size() - start_;
    if (available == 0) return false;
    if (b[0] != kMagicV2 && b[0] != kMagicV1) {
      const uint8_t* end = b + available;
      const uint8_t* next = std::find_if(b, end, [](uint8_t c) {
        return c == kMagicV2 || c == kMagicV1;
      });
      stats_.skipped_bytes += static_cast<uint64_t>(next - b);
      start_ += static_cast<size_t>(next - b);
      continue;
    }
    const bool v2 = b[0] == kMagicV2;
    const size_t header = v2 ? kHeaderLengthV2 : kHeaderLengthV1;
    if (available < 3) return false;
    const uint8_t length = b[1];
    const uint8_t incompat = v2 ? b[2] : 0;
    const size_t total = header + length + 2 + ((incompat & kIncompatSigned) ? kSignatureLength : 0);
    if (available < total) return false;
    const uint32_t id = v2 ? (b[7] | (b[8] << 8) | (static_cast<uint32_t>(b[9]) << 16)) : b[5];
    const MessageInfo* info = FindMessageInfo(id);
    if (info != nullptr) {
      uint16_t crc = CrcAccumulate(b + 1, header - 1 + length, kCrcInit);
      crc = CrcAccumulate(info->crc_extra, crc);
      const uint16_t got = static_cast<uint16_t>(b[header + length] | (b[header + length + 1] << 8));
      // v1 frames are never truncated: a shorter payload is not this message.
      if (crc != got || (!v2 && length < info->min_length)) {
        ++stats_.crc_errors;
        ++start_;
        continue;
      }
    } else {
      // Unverifiable: accept only at a known boundary, with flags this parser knows.
      const bool followed = available == total ? AtBoundary(start_ + total)
                                               : (b[total] == kMagicV2 || b[total] == kMagicV1);
      if (!followed || (incompat & ~kIncompatSigned) != 0) {
        if (available == total && !AtBoundary(start_ + total)) return false;
        ++stats_.skipped_bytes;
        ++start_;
        continue;
      }
    }
    if ((incompat & ~kIncompatSigned) != 0) {
      ++stats_.unsupported_flags;
      start_ += total;
      continue;
    }
    if (verifier_ != nullptr) {
      const SignatureCheck check = v2 ? verifier_->Check(b, total) : SignatureCheck::kUnsigned;
      if (check != SignatureCheck::kAccepted) {
        if (check == SignatureCheck::kUnsigned) ++stats_.unsigned_rejected;
        if (check == SignatureCheck::kBadSignature) ++stats_.bad_signatures;
        if (check == SignatureCheck::kReplayed) ++stats_.replays;
        start_ += total;
        continue;
      }
    }
    frame->version = v2 ? 2 : 1;
    frame->incompat_flags = incompat;
    frame->compat_flags = v2 ? b[3] : 0;
    frame->seq = v2 ? b[4] : b[2];
    frame->system_id = v2 ? b[5] : b[3];
    frame->component_id = v2 ? b[6] : b[4];
    frame->message_id = id;
    frame->payload_length = length;
    frame->known = info != nullptr;
    std::memcpy(frame->raw.data(), b, total);
    frame->raw_length = static_cast<uint16_t>(total);
    start_ += total;
    ++stats_.frames;
    if (info == nullptr) ++stats_.unknown_messages;
    TrackSequence(*frame);
    return true;
  }
}

}  // namespace capsule::firmware_bridge
