/* Bare-metal example: replay a recorded input sequence through the generated
 * controller and print, per sample, the status and the raw IEEE-754 bits of u and
 * diag as hex words (exact, and no printf/float formatting needed):
 *
 *   begin
 *   SSSSSSSS UUUUUUUU UUUUUUUU DDDDDDDD ...   (one line per sample)
 *   end
 *
 * input_sequence.h (written by smehs_sym.codegen.input_sequence_header) defines
 * P_SEQ_LENGTH, P_seq_y and P_seq_r (aliased CTRL_SEQ_LENGTH, ctrl_seq_y,
 * ctrl_seq_r). The same file
 * runs on the host (host/semihosting_host.c) for the host-vs-target comparison. */
#include <string.h>

#include "ctrl_alias.h"
#include "input_sequence.h"
#include "semihosting.h"

#define WORD_DIGITS (2 * (int)sizeof(ctrl_real_t))

static ctrl_state_t state; /* .bss */
static char line[(CTRL_N_U + CTRL_N_DIAG + 2) * 17 + 2];

static char* put_hex(char* p, unsigned long long bits, int digits) {
  static const char hex[] = "0123456789abcdef";
  int k;
  for (k = digits - 1; k >= 0; --k) *p++ = hex[(bits >> (4 * k)) & 0xFULL];
  *p++ = ' ';
  return p;
}

static char* put_real(char* p, ctrl_real_t v) {
  unsigned long long bits = 0;
  if (sizeof v == 4) {
    unsigned int b32;
    memcpy(&b32, &v, sizeof b32);
    bits = b32;
  } else {
    memcpy(&bits, &v, sizeof bits);
  }
  return put_hex(p, bits, WORD_DIGITS);
}

int main(void) {
  ctrl_real_t u[CTRL_N_U], diag[CTRL_N_DIAG + 1];
  int k, d, status;
  status = ctrl_init(&state, &ctrl_default_params, ctrl_seq_y[0], ctrl_seq_r[0]);
  if (status != CTRL_STATUS_OK) {
    sh_write0("init failed\n");
    return 1;
  }
  sh_write0("begin\n");
  for (k = 0; k < CTRL_SEQ_LENGTH; ++k) {
    char* p = line;
    status = ctrl_step(&state, ctrl_seq_y[k], ctrl_seq_r[k], u, diag);
    p = put_hex(p, (unsigned long long)(unsigned int)status, 8);
    for (d = 0; d < CTRL_N_U; ++d) p = put_real(p, u[d]);
    for (d = 0; d < CTRL_N_DIAG; ++d) p = put_real(p, diag[d]);
    p[-1] = '\n';
    *p = '\0';
    sh_write0(line);
  }
  sh_write0("end\n");
  return 0;
}
