// The console: LPUART6 on the Teensy 4.1's pins 1 (TX, pad GPIO_AD_B0_02) and 0 (RX, pad
// GPIO_AD_B0_03), 115200 baud 8N1, transmit only, polled (no interrupt, no buffer).
#pragma once

#include <cstddef>

namespace t41 {

// Clock gate, UART clock root (24 MHz oscillator), pad mux, baud rate, transmitter on.
void uart_init();
// True once uart_init has run (the fault handler prints only then).
bool uart_ready();
// Blocks until every byte is in the transmit FIFO.
void uart_write(const char* s, std::size_t n);

}  // namespace t41
