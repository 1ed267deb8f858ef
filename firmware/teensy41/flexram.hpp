// The FlexRAM bank split of this image: 512 KB of on-chip RAM in 16 banks of 32 KB, each bank
// ITCM, DTCM, OCRAM or unused (IOMUXC_GPR_GPR17, 2 bits a bank, bank 0 in bits 1:0).
//
//   banks  0..3   ITCM   128 KB at 0x00000000   code copied from flash (the controller step)
//   banks  4..11  DTCM   256 KB at 0x20000000   .data, .rodata, .bss, the stack at the top
//   banks 12..15  OCRAM  128 KB at 0x20280000   FlexRAM's OCRAM part, unused by the image
//
// The TCM sizes must be powers of two (GPR14 encodes them as 2^k KB), which rules out the
// 128/384 split; this one keeps the DTCM at 256 KB and leaves a quarter to OCRAM, so that the
// boot ROM's own OCRAM use stays mapped while the reset handler runs. imxrt1062.ld uses the same
// sizes; tools/check_image.py decodes the words below from the ELF and checks the linker script's
// sections against them.
#pragma once

#include <cstdint>

namespace t41 {

constexpr int kBankKb = 32;
constexpr int kItcmBanks = 4;
constexpr int kDtcmBanks = 8;
constexpr int kBanks = 16;

// GPR17: 0b11 ITCM, 0b10 DTCM, 0b01 OCRAM.
constexpr std::uint32_t bank_config() {
  std::uint32_t v = 0;
  for (int b = 0; b < kBanks; ++b) {
    const std::uint32_t kind = b < kItcmBanks ? 3u : b < kItcmBanks + kDtcmBanks ? 2u : 1u;
    v |= kind << (2 * b);
  }
  return v;
}

// GPR14 size code of a TCM of kb kilobytes: 0 for none, else log2(kb) + 1 (4 KB = 3 ... 512 KB = 10).
constexpr std::uint32_t tcm_size_code(int kb) {
  std::uint32_t code = 0;
  if (kb > 0) {
    code = 1;
    for (int k = kb; k > 1; k /= 2) ++code;
  }
  return code;
}

// GPR14: CM7_CFGITCMSZ in bits 19:16, CM7_CFGDTCMSZ in bits 23:20.
constexpr std::uint32_t tcm_sizes() {
  return (tcm_size_code(kItcmBanks * kBankKb) << 16) | (tcm_size_code(kDtcmBanks * kBankKb) << 20);
}

static_assert(bank_config() == 0x55AAAAFFu, "banks 0-3 ITCM, 4-11 DTCM, 12-15 OCRAM");
static_assert(tcm_sizes() == 0x00980000u, "ITCM 128 KB (code 8), DTCM 256 KB (code 9)");

}  // namespace t41

// The words the reset handler writes (read from flash before the stack exists), in this order.
extern "C" const std::uint32_t mpc3_t41_flexram[2];
