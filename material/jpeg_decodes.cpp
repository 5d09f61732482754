// See jpeg_decodes.h.
#include "material/jpeg_decodes.h"

#include <csetjmp>
#include <cstdio>
#include <vector>

#include <jpeglib.h>

namespace toonbake {

namespace {

// libjpeg reports errors through error_exit, which must not return: it
// jumps back to jpegDecodes. Warnings (negative message levels) are counted.
struct ErrorTrap {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  int warnings = 0;
};

[[noreturn]] void onError(j_common_ptr info) { std::longjmp(reinterpret_cast<ErrorTrap*>(info->err)->jump, 1); }

void onMessage(j_common_ptr info, int level) {
  if (level < 0) ++reinterpret_cast<ErrorTrap*>(info->err)->warnings;
}

// The decode itself, apart from the setjmp frame (no objects with
// destructors may live across a longjmp).
bool decodeScaled(jpeg_decompress_struct& d, ErrorTrap& trap, std::vector<JSAMPLE>& row) {
  jpeg_read_header(&d, TRUE);
  d.scale_num = 1;
  d.scale_denom = 8;
  d.dct_method = JDCT_IFAST;
  d.do_fancy_upsampling = FALSE;
  jpeg_start_decompress(&d);
  row.resize(size_t(d.output_width) * size_t(d.output_components));
  while (d.output_scanline < d.output_height) {
    JSAMPROW rows[1] = {row.data()};
    jpeg_read_scanlines(&d, rows, 1);
  }
  jpeg_finish_decompress(&d);
  return trap.warnings == 0;
}

}  // namespace

bool jpegDecodes(const uint8_t* data, size_t size) {
  if (size == 0 || size > size_t(~0ul)) return false;
  jpeg_decompress_struct d;
  ErrorTrap trap;
  d.err = jpeg_std_error(&trap.manager);
  trap.manager.error_exit = onError;
  trap.manager.emit_message = onMessage;
  std::vector<JSAMPLE> row;  // outlives the jump: declared before setjmp
  jpeg_create_decompress(&d);
  if (setjmp(trap.jump) != 0) {
    jpeg_destroy_decompress(&d);
    return false;
  }
  jpeg_mem_src(&d, data, static_cast<unsigned long>(size));
  const bool ok = decodeScaled(d, trap, row);
  jpeg_destroy_decompress(&d);
  return ok;
}

}  // namespace toonbake
