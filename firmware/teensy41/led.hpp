// The Teensy 4.1's LED: pin 13 = pad GPIO_B0_03 = GPIO2 bit 3 (high: on).
#pragma once

namespace t41 {

void led_init();  // clock gate, pad mux (ALT5 GPIO), output, off
void led_toggle();

}  // namespace t41
