"""The 2400-baud RF link: way/power commands out as UUU frames over pyserial."""
