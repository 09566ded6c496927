#pragma once
// A walk over the length fields of an image file before a library that trusts them opens it.
// OpenEXR 3.1 allocates and clears whatever length a header attribute claims, and Debian's
// libpng whatever a text chunk claims: a file of a few hundred bytes that says 1.3 GB costs
// 1.3 GB and seconds of memset (both found by fuzz_texture). Every such length is checked
// against the bytes the file has, so a damaged file ends in a short error instead.
#include <string>

namespace umbra {

// OpenEXR (every attribute of every part header) and PNG (every chunk) by their magic numbers,
// whatever the file's name; other files return quietly, for their own readers. Throws
// std::runtime_error naming the path, the attribute or chunk, and the problem.
void check_image_lengths(const std::string& path);

} // namespace umbra
