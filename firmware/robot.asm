; robot.asm: the robot side of the RF link (thesis 2.1, 2.2, Figure 2.4; INTERFACES.md, Firmware).
;
; PIC16F877 at 4 MHz (1 us per instruction cycle), for gpasm (gputils).
;   RC7/RX   USART receive, 2400 baud 8N1, from the RF receiver's Dout
;   RB0..RB1 robot number, the pin levels in binary (DIP switch to +5 V with 10k pull-downs;
;            3 = accept nothing)
;   RC2/CCP1 left motor PWM,  RD0 left forward,  RD1 left backward
;   RC1/CCP2 right motor PWM, RD2 right forward, RD3 right backward
;   RB7      alive/battery LED, toggled every LED_TICKS Timer0 overflows
;
; Everything runs from the interrupt routine; the main loop only clears the watchdog.
;   USART receive -> the packet state machine (same rules as soccer_msgs_py.rf_protocol.StreamDecoder):
;                    UUU, then 1..RF_PACKET_MAX address/way/power triples (thesis 2.1.2, 2.3);
;                    this robot's triple is taken from any place in the packet
;   Timer1        -> the 100 ms run time of a good triple for this robot (one-shot, reloaded
;                    by each)
;   Timer0        -> the LED
; Timer2 is the PWM time base for CCP1 and CCP2.

        list    p=16f877, r=dec
        #include <p16f877.inc>
        ; Message 302 ("register not in bank 0") is the assembler reminding us of banking on
        ; every bank-1 register; the bank bits are set by hand below (init only).
        errorlevel -302
        ; the RF constants and the lookup tables, generated from rf_table.json
        #include "way_table.inc"

        __CONFIG _XT_OSC & _WDT_ON & _PWRTE_ON & _BODEN_ON & _LVP_OFF & _CPD_OFF & _WRT_OFF & _DEBUG_OFF & _CP_OFF

; ---------------------------------------------------------------- constants
FOSC            EQU     D'4000000'              ; INTERFACES.md: clock 4 MHz
; USART: BRGH = 1, baud = FOSC / (16 (SPBRG + 1)): 103 gives 2403.8 baud (+0.16 %)
SPBRG_VALUE     EQU     (FOSC / (16 * RF_BAUD)) - 1
; Timer1 with prescale 1:8 counts 125000 per second: the frame's run time in counts
T1_PRESCALE     EQU     8
T1_RUN_COUNTS   EQU     (RF_TIMEOUT_MS * (FOSC / 4 / 1000)) / T1_PRESCALE
TMR1_RELOAD     EQU     0x10000 - T1_RUN_COUNTS
; Timer0 with prescale 1:256 overflows every 65.536 ms; 8 of them = one LED toggle (~1 Hz)
LED_TICKS       EQU     8
LED_BIT         EQU     7                       ; RB7
ROBOT_MASK      EQU     0x03                    ; RB0..RB1
PWM_MODE        EQU     0x0C                    ; CCPxCON: PWM, duty low bits 0

; ---------------------------------------------------------------- variables
; 0x70..0x7F is mapped into every bank, so the interrupt routine needs no bank switching
; to save context and nothing here depends on RP0/RP1.
        cblock  0x70
        w_save
        status_save
        pclath_save
        rx_byte                 ; the byte just received
        rx_state                ; 0 = preamble/address, 1 = want way, 2 = want power,
                                ; 3 = after a good triple (an address continues the packet)
        rx_triples              ; good triples so far in this packet
        rx_preamble             ; consecutive 0x55 seen, saturating at RF_PREAMBLE_MIN
        rx_addr                 ; robot number of the triple being received (0..2)
        rx_way                  ; its way (1..9)
        my_robot                ; from RB0..RB1 at reset (3 = none)
        entry                   ; way-table entry of the frame being applied
        power_tmp               ; power of one wheel while it is being applied
        led_count
        frames_ok               ; good frames for this robot (diagnostic, wraps at 256)
        rx_errors               ; framing and overrun errors seen (diagnostic, wraps)
        delay_count
        endc

; ---------------------------------------------------------------- vectors
        org     0x0000
        goto    main

        org     0x0004
        goto    isr

; The generated tables (way -> direction pins and 'full' flags, power -> duty) sit here, in
; the first 256 words, so that a computed goto with PCLATH = 0 reaches all of them.
        RF_TABLES
        if HIGH(way_lookup) != HIGH(duty_ccpcon_end)
        error "the lookup tables cross a 256-word page"
        endif

; ---------------------------------------------------------------- interrupt routine
isr
        movwf   w_save
        swapf   STATUS, W
        clrf    STATUS                  ; bank 0
        movwf   status_save
        movf    PCLATH, W
        movwf   pclath_save
        movlw   HIGH way_lookup
        movwf   PCLATH
isr_poll
        ; Every source is handled until none is pending; receive first (a byte every 4.2 ms).
        btfsc   PIR1, RCIF
        goto    on_rx
        btfsc   PIR1, TMR1IF
        goto    on_run_timeout
        btfsc   INTCON, T0IF
        goto    on_led_tick
        movf    pclath_save, W
        movwf   PCLATH
        swapf   status_save, W
        movwf   STATUS
        swapf   w_save, F
        swapf   w_save, W
        retfie

; ---- Timer1: 100 ms after the last good frame for this robot: stop both motors
on_run_timeout
        bcf     T1CON, TMR1ON
        bcf     PIR1, TMR1IF
        call    motors_stop
        goto    isr_poll

; ---- Timer0: the LED
on_led_tick
        bcf     INTCON, T0IF
        decfsz  led_count, F
        goto    isr_poll
        movlw   LED_TICKS
        movwf   led_count
        movlw   1 << LED_BIT
        xorwf   PORTB, F                ; RB0..RB6 are inputs: writing their latches is harmless
        goto    isr_poll

; ---- USART: one received byte through the packet state machine
on_rx
        ; RCSTA's error bits belong to the byte at the head of the FIFO: read them first.
        btfsc   RCSTA, OERR
        goto    rx_overrun
        btfsc   RCSTA, FERR
        goto    rx_framing_error
        movf    RCREG, W
        movwf   rx_byte
        movf    rx_state, W
        btfsc   STATUS, Z
        goto    rx_want_address
        xorlw   1
        btfsc   STATUS, Z
        goto    rx_want_way
        xorlw   1 ^ 3                   ; W = state ^ 3
        btfsc   STATUS, Z
        goto    rx_after_triple
        ; state 2: the power byte, 0..RF_MAX_POWER
        movlw   RF_MAX_POWER + 1
        subwf   rx_byte, W              ; C = 1 when byte >= RF_MAX_POWER + 1
        btfsc   STATUS, C
        goto    rx_bad
        clrf    rx_state                ; a whole good triple
        clrf    rx_preamble
        incf    rx_triples, F
        movlw   RF_PACKET_MAX
        subwf   rx_triples, W           ; C = 1 when the packet is full
        movlw   3                       ; (movlw leaves C alone)
        btfss   STATUS, C
        movwf   rx_state                ; room for another triple: an address may follow
        movf    rx_addr, W
        xorwf   my_robot, W
        btfss   STATUS, Z
        goto    isr_poll                ; for another robot: changes nothing
        call    apply_frame
        goto    isr_poll

; After a good triple: an address starts the next triple of the packet; any other byte ends
; the packet and is read as a byte between packets (a 0x55 begins the next preamble).
rx_after_triple
        movlw   RF_ADDRESS_BASE
        subwf   rx_byte, W              ; W = byte - 40 = robot number (wraps below 40)
        movwf   rx_addr
        sublw   RF_MAX_ROBOTS - 1       ; C = 1 when robot <= MAX_ROBOTS - 1
        btfss   STATUS, C
        goto    rx_end_packet
        movlw   1
        movwf   rx_state
        goto    isr_poll
rx_end_packet
        clrf    rx_state                ; rx_preamble is 0 since the power byte
        goto    rx_want_address

rx_want_way
        movlw   RF_WAY_MIN
        subwf   rx_byte, W              ; W = byte - WAY_MIN (wraps for byte < WAY_MIN)
        sublw   RF_WAY_MAX - RF_WAY_MIN ; C = 1 when byte - WAY_MIN <= WAY_MAX - WAY_MIN
        btfss   STATUS, C
        goto    rx_bad
        movf    rx_byte, W
        movwf   rx_way
        movlw   2
        movwf   rx_state
        goto    isr_poll

rx_want_address
        movf    rx_byte, W
        xorlw   RF_PREAMBLE
        btfss   STATUS, Z
        goto    rx_not_preamble
        ; one more 0x55: the count saturates (any number >= RF_PREAMBLE_MIN is a preamble)
        movlw   RF_PREAMBLE_MIN
        subwf   rx_preamble, W          ; C = 1 when count >= MIN
        btfss   STATUS, C
        incf    rx_preamble, F
        goto    isr_poll
rx_not_preamble
        movlw   RF_PREAMBLE_MIN
        subwf   rx_preamble, W          ; C = 1 when a whole preamble came before this byte
        clrf    rx_preamble             ; (clrf leaves C alone)
        btfss   STATUS, C
        goto    isr_poll                ; no preamble: not an address
        movlw   RF_ADDRESS_BASE
        subwf   rx_byte, W              ; W = byte - 40 = robot number (wraps below 40)
        movwf   rx_addr
        sublw   RF_MAX_ROBOTS - 1       ; C = 1 when robot <= MAX_ROBOTS - 1
        btfss   STATUS, C
        goto    isr_poll                ; not an address: wait for the next preamble
        clrf    rx_triples              ; the first triple of a packet
        movlw   1
        movwf   rx_state
        goto    isr_poll

; A bad byte drops its triple and the rest of the packet (the triples before it stand).
; A bad 0x55 is the first byte of the next preamble.
rx_bad
        clrf    rx_state
        clrf    rx_preamble
        movf    rx_byte, W
        xorlw   RF_PREAMBLE
        btfsc   STATUS, Z
        incf    rx_preamble, F
        goto    isr_poll

; A byte without its stop bit is no byte: read it (clears FERR) and drop the frame.
rx_framing_error
        movf    RCREG, W
        incf    rx_errors, F
        goto    rx_restart

; The FIFO overflowed (cannot happen at 2400 baud with this routine, but never lock up):
; restart the receiver and drop the frame.
rx_overrun
        bcf     RCSTA, CREN
        movf    RCREG, W
        movf    RCREG, W
        bsf     RCSTA, CREN
        incf    rx_errors, F
rx_restart
        clrf    rx_state
        clrf    rx_preamble
        goto    isr_poll

; ---------------------------------------------------------------- motors
; apply_frame: set both motors from the way/power table for rx_way and the power in rx_byte,
; then (re)start the 100 ms run time. Needs PCLATH = HIGH way_lookup.
apply_frame
        movf    rx_way, W
        call    way_lookup
        movwf   entry
        ; left wheel: power, or full when the way says so; 0 when it has no direction
        movf    rx_byte, W
        btfsc   entry, WT_LEFT_FULL
        movlw   RF_MAX_POWER
        movwf   power_tmp
        movlw   WT_LEFT_DIRS
        andwf   entry, W
        btfsc   STATUS, Z
        clrf    power_tmp
        movf    power_tmp, W
        call    duty_high
        movwf   CCPR1L
        movf    power_tmp, W
        call    duty_ccpcon
        movwf   CCP1CON
        ; right wheel
        movf    rx_byte, W
        btfsc   entry, WT_RIGHT_FULL
        movlw   RF_MAX_POWER
        movwf   power_tmp
        movlw   WT_RIGHT_DIRS
        andwf   entry, W
        btfsc   STATUS, Z
        clrf    power_tmp
        movf    power_tmp, W
        call    duty_high
        movwf   CCPR2L
        movf    power_tmp, W
        call    duty_ccpcon
        movwf   CCP2CON
        ; direction pins
        movf    entry, W
        andlw   WT_DIR_MASK
        movwf   PORTD
        ; run for RF_TIMEOUT_MS from now (writing TMR1 also clears its prescaler)
        bcf     T1CON, TMR1ON
        movlw   HIGH TMR1_RELOAD
        movwf   TMR1H
        movlw   LOW TMR1_RELOAD
        movwf   TMR1L
        bcf     PIR1, TMR1IF
        bsf     T1CON, TMR1ON
        incf    frames_ok, F
        return

; motors_stop: both direction pins low and duty 0 (INTERFACES.md: a stopped motor).
motors_stop
        clrf    PORTD
        clrf    CCPR1L
        clrf    CCPR2L
        movlw   PWM_MODE
        movwf   CCP1CON
        movwf   CCP2CON
        return

; ---------------------------------------------------------------- start
main
        clrf    STATUS                  ; bank 0
        clrf    INTCON
        ; motors stopped before any pin becomes an output
        clrf    PORTD
        clrf    PORTC
        clrf    PORTB
        clrf    CCPR1L
        clrf    CCPR2L
        clrf    T1CON                   ; Timer1 off until the first good frame
        bsf     STATUS, RP0             ; ---- bank 1
        movlw   0x06                    ; PORTA and PORTE digital (no analogue inputs used)
        movwf   ADCON1
        movlw   0xF0                    ; RD0..RD3 outputs (direction), RD4..RD7 inputs
        movwf   TRISD
        movlw   b'11111001'             ; RC1 (CCP2), RC2 (CCP1) outputs; RC7 (RX) input
        movwf   TRISC
        movlw   b'01111111'             ; RB7 (LED) output, RB0..RB6 inputs
        movwf   TRISB
        ; RBPU = 1: no weak pull-ups (the DIP switch has its own pull-downs, so the pin
        ; levels are the robot number); Timer0 on the instruction clock with the prescaler
        ; (1:256); the watchdog then runs without one (18 ms nominal).
        movlw   b'10000111'
        movwf   OPTION_REG
        movlw   PWM_PR2
        movwf   PR2
        movlw   SPBRG_VALUE
        movwf   SPBRG
        movlw   1 << BRGH               ; asynchronous, high baud rate, transmitter off
        movwf   TXSTA
        movlw   (1 << RCIE) | (1 << TMR1IE)
        movwf   PIE1
        bcf     STATUS, RP0             ; ---- bank 0
        movlw   PWM_MODE
        movwf   CCP1CON
        movwf   CCP2CON
        movlw   1 << TMR2ON             ; Timer2 on, prescale 1, postscale 1: 4 kHz PWM
        movwf   T2CON
        movlw   b'00110000'             ; Timer1 prescale 1:8, internal clock, still off
        movwf   T1CON
        clrf    TMR1H
        clrf    TMR1L
        clrf    rx_state
        clrf    rx_preamble
        clrf    rx_triples
        clrf    frames_ok
        clrf    rx_errors
        movlw   LED_TICKS
        movwf   led_count
        ; let the switch lines settle (~0.8 ms) after power-up, then read the robot number
        clrf    delay_count
settle
        clrwdt
        decfsz  delay_count, F
        goto    settle
        movf    PORTB, W
        andlw   ROBOT_MASK
        movwf   my_robot
        ; receiver on
        movlw   (1 << SPEN) | (1 << CREN)
        movwf   RCSTA
        clrf    PIR1
        clrf    TMR0
        bcf     INTCON, T0IF
        movlw   (1 << GIE) | (1 << PEIE) | (1 << T0IE)
        movwf   INTCON
idle
        clrwdt
        goto    idle

        end
