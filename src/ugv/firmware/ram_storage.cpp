#include "ugv/firmware/ram_storage.h"

#include <algorithm>
#include <cstring>

namespace ugv::firmware {

bool RamStorage::Mount(std::string*) { return true; }

RamStorage::File* RamStorage::Find(std::string_view name) {
  for (File& f : files_) {
    if (f.used && name == std::string_view(f.name.data())) return &f;
  }
  return nullptr;
}

RamStorage::File* RamStorage::Create(std::string_view name) {
  if (name.empty() || name.size() > kMaxName || name.find('/') != std::string_view::npos)
    return nullptr;
  if (File* f = Find(name)) return f;
  for (File& f : files_) {
    if (f.used) continue;
    f.used = true;
    std::memcpy(f.name.data(), name.data(), name.size());
    f.name[name.size()] = '\0';
    f.size = 0;
    return &f;
  }
  return nullptr;
}

std::vector<FileInfo> RamStorage::List() {
  std::vector<FileInfo> out;
  for (const File& f : files_) {
    if (f.used) out.push_back({std::string(f.name.data()), f.size});
  }
  return out;
}

bool RamStorage::ReadFile(std::string_view name, std::string* content, std::string* reason) {
  const File* f = Find(name);
  if (f == nullptr) {
    if (reason) *reason = "no such file in the storage";
    return false;
  }
  content->assign(f->data.data(), f->size);
  return true;
}

bool RamStorage::WriteFileAtomic(std::string_view name, std::string_view content) {
  if (content.size() > kFileCapacity) return false;
  File* f = Create(name);
  if (f == nullptr) return false;
  std::memcpy(f->data.data(), content.data(), content.size());
  f->size = content.size();
  return true;
}

bool RamStorage::Remove(std::string_view name) {
  File* f = Find(name);
  if (f == nullptr) return false;
  f->used = false;
  return true;
}

int RamStorage::CreateNew(std::string_view name) {
  if (Find(name) != nullptr) return kNameTaken;
  File* f = Create(name);
  return f == nullptr ? -1 : static_cast<int>(f - files_.data());
}

bool RamStorage::Append(int handle, std::span<const char> bytes) {
  if (handle < 0 || static_cast<std::size_t>(handle) >= kMaxFiles ||
      !files_[static_cast<std::size_t>(handle)].used) {
    return false;
  }
  File& f = files_[static_cast<std::size_t>(handle)];
  if (f.size + bytes.size() > kFileCapacity) return false;
  std::memcpy(f.data.data() + f.size, bytes.data(), bytes.size());
  f.size += bytes.size();
  return true;
}

}  // namespace ugv::firmware
