// The boot structures the i.MX RT1062 boot ROM reads from the FlexSPI NOR flash (reference
// manual, "System Boot": serial NOR boot through FlexSPI), written from the documented layout:
//
//   0x60000000  FlexSPI NOR configuration block, 512 bytes: how to read the flash (the ROM
//               starts with a slow 1-pad read of this block, then switches to what it says)
//   0x60001000  image vector table (IVT), 32 bytes: where to jump, where the boot data is
//   0x60001020  boot data, 16 bytes: the image's start and length in flash, no plugin
//
// The flash is the Teensy 4.1's Winbond W25Q64JV (8 MB, quad I/O). imxrt1062.ld places the three
// sections at these addresses; tools/check_image.py checks them in the ELF and in the .hex.
#include <cstddef>
#include <cstdint>

extern "C" {
void mpc3_t41_reset();             // startup.cpp
extern const char __flash_start__[];       // imxrt1062.ld: 0x60000000
extern const char __flash_image_size__[];  // imxrt1062.ld: bytes of flash the image occupies
}

namespace {

// ---- FlexSPI NOR configuration block ---------------------------------------------------------

// A FlexSPI LUT instruction: opcode (6 bits), pads as log2 of the pad count (2 bits), operand.
constexpr std::uint16_t instr(std::uint16_t opcode, std::uint16_t log2_pads, std::uint16_t operand) {
  return static_cast<std::uint16_t>((opcode << 10) | (log2_pads << 8) | operand);
}
// Two instructions a word, the first in the low half.
constexpr std::uint32_t lut(std::uint16_t first, std::uint16_t second) {
  return static_cast<std::uint32_t>(first) | (static_cast<std::uint32_t>(second) << 16);
}
constexpr std::uint16_t kCmdSdr = 0x01, kRaddrSdr = 0x02, kReadSdr = 0x09, kDummySdr = 0x0C,
                        kStop = 0x00;
constexpr std::uint16_t kPads1 = 0, kPads4 = 2;

struct FlexspiNorConfig {
  // FlexSPI memory configuration (448 bytes).
  std::uint32_t tag;                 // 0x000 'FCFB'
  std::uint32_t version;             // 0x004 'V' major minor bugfix
  std::uint32_t reserved0;           // 0x008
  std::uint8_t read_sample_clk_src;  // 0x00C 0 internal loopback, 1 loopback from DQS pad, 3 flash DQS
  std::uint8_t cs_hold_time;         // 0x00D serial clock cycles
  std::uint8_t cs_setup_time;        // 0x00E
  std::uint8_t column_address_width; // 0x00F 0 for serial NOR
  std::uint8_t device_mode_cfg_enable;  // 0x010
  std::uint8_t reserved1;               // 0x011
  std::uint16_t wait_time_cfg_commands; // 0x012
  std::uint32_t device_mode_seq;        // 0x014
  std::uint32_t device_mode_arg;        // 0x018
  std::uint8_t config_cmd_enable;       // 0x01C
  std::uint8_t reserved2[3];            // 0x01D
  std::uint32_t config_cmd_seqs[3];     // 0x020
  std::uint32_t reserved3;              // 0x02C
  std::uint32_t config_cmd_args[3];     // 0x030
  std::uint32_t reserved4;              // 0x03C
  std::uint32_t controller_misc_option; // 0x040
  std::uint8_t device_type;             // 0x044 1 serial NOR
  std::uint8_t sflash_pad_type;         // 0x045 pads of the data lines: 1, 2, 4 or 8
  std::uint8_t serial_clk_freq;         // 0x046 1 30, 2 50, 3 60, 4 75, 5 80, 6 100 MHz ...
  std::uint8_t lut_custom_seq_enable;   // 0x047
  std::uint32_t reserved5[2];           // 0x048
  std::uint32_t sflash_a1_size;         // 0x050 bytes of the flash on port A, chip select 1
  std::uint32_t sflash_a2_size;         // 0x054
  std::uint32_t sflash_b1_size;         // 0x058
  std::uint32_t sflash_b2_size;         // 0x05C
  std::uint32_t pad_setting_override[4];  // 0x060 CS, SCLK, data, DQS (0: ROM defaults)
  std::uint32_t timeout_ms;             // 0x070
  std::uint32_t command_interval;       // 0x074
  std::uint16_t data_valid_time[2];     // 0x078
  std::uint16_t busy_offset;            // 0x07C
  std::uint16_t busy_bit_polarity;      // 0x07E
  std::uint32_t lookup_table[64];       // 0x080 16 sequences of 8 instructions
  std::uint32_t lut_custom_seq[12];     // 0x180
  std::uint32_t reserved6[4];           // 0x1B0
  // Serial NOR specifics (64 bytes).
  std::uint32_t page_size;              // 0x1C0
  std::uint32_t sector_size;            // 0x1C4
  std::uint8_t ip_cmd_serial_clk_freq;  // 0x1C8 0: unchanged
  std::uint8_t is_uniform_block_size;   // 0x1C9
  std::uint8_t reserved7[6];            // 0x1CA
  std::uint32_t block_size;             // 0x1D0
  std::uint32_t reserved8[11];          // 0x1D4
};
static_assert(offsetof(FlexspiNorConfig, read_sample_clk_src) == 0x0C, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, controller_misc_option) == 0x40, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, device_type) == 0x44, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, sflash_a1_size) == 0x50, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, lookup_table) == 0x80, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, page_size) == 0x1C0, "FCFB layout");
static_assert(offsetof(FlexspiNorConfig, block_size) == 0x1D0, "FCFB layout");
static_assert(sizeof(FlexspiNorConfig) == 512, "FCFB layout");

constexpr FlexspiNorConfig flexspi_config() {
  FlexspiNorConfig c{};
  c.tag = 0x42464346;      // "FCFB" in memory order
  c.version = 0x56010000;  // V1.0.0
  // 60 MHz is conservative for the W25Q64JV (133 MHz) and needs no delay tuning; the DQS pad
  // loopback is the documented sample clock for quad reads above 30 MHz. Hot code runs from ITCM,
  // so the flash speed matters only at boot.
  c.read_sample_clk_src = 1;
  c.cs_hold_time = 3;
  c.cs_setup_time = 3;
  c.device_type = 1;
  c.sflash_pad_type = 4;
  c.serial_clk_freq = 3;  // 60 MHz
  c.sflash_a1_size = 8u * 1024 * 1024;
  // Sequence 0, the read the ROM and the AHB bus use for XIP: Fast Read Quad I/O (0xEB) on
  // 1 pad, a 24-bit address on 4 pads, 6 dummy clocks (the W25Q64JV's 2 mode clocks and 4 wait
  // clocks; the mode bits are not driven, so its continuous-read mode stays off), then data on
  // 4 pads until the transfer ends.
  c.lookup_table[0] = lut(instr(kCmdSdr, kPads1, 0xEB), instr(kRaddrSdr, kPads4, 24));
  c.lookup_table[1] = lut(instr(kDummySdr, kPads4, 6), instr(kReadSdr, kPads4, 4));
  c.lookup_table[2] = lut(instr(kStop, kPads1, 0), instr(kStop, kPads1, 0));
  c.page_size = 256;
  c.sector_size = 4096;
  c.block_size = 64 * 1024;
  c.is_uniform_block_size = 0;
  return c;
}

// ---- image vector table and boot data -------------------------------------------------------

struct BootData {
  const void* start;   // the image's first byte in flash: the configuration block
  const void* length;  // bytes of flash from start (an absolute linker symbol's address)
  std::uint32_t plugin;  // 0: the image is not a boot plugin
  std::uint32_t reserved;
};

struct Ivt {
  std::uint32_t header;       // tag 0xD1, length 0x0020 (big-endian), version 0x41
  void (*entry)();            // the reset handler (Thumb address)
  std::uint32_t reserved1;
  const void* dcd;            // device configuration data: none
  const BootData* boot_data;
  const Ivt* self;            // the IVT's own address: the ROM checks it
  const void* csf;            // command sequence file (HAB signature): none
  std::uint32_t reserved2;
};
static_assert(sizeof(Ivt) == 32 && sizeof(BootData) == 16, "IVT layout");

}  // namespace

extern "C" {

extern const FlexspiNorConfig mpc3_t41_flexspi_config;
[[gnu::section(".boot.flexspi"), gnu::used]] const FlexspiNorConfig mpc3_t41_flexspi_config = flexspi_config();

extern const BootData mpc3_t41_boot_data;
[[gnu::section(".boot.data"), gnu::used]] const BootData mpc3_t41_boot_data = {__flash_start__, __flash_image_size__, 0, 0};

extern const Ivt mpc3_t41_ivt;
[[gnu::section(".boot.ivt"), gnu::used]] const Ivt mpc3_t41_ivt = {0x412000D1, mpc3_t41_reset, 0, nullptr, &mpc3_t41_boot_data,
                          &mpc3_t41_ivt, nullptr, 0};

}  // extern "C"
