//! Flight gains: the design rule that builds a cascade's gains from the vehicle's parameters and the control
//! rate (SPEC §2.7, beyond the paper), for NN-NFTSMC ([`NnNftsmcGains::for_vehicle`]), its known-bound
//! ablation ([`NftsmcGains::for_vehicle`]) and GFTSMC ([`GftsmcGains::for_vehicle`]); each law's
//! [`FlightRule`] is implemented beside the law, on this module's shared design.
//!
//! [`NnNftsmcGains::for_vehicle`]: crate::nn_nftsmc::NnNftsmcGains::for_vehicle
//! [`NftsmcGains::for_vehicle`]: crate::nftsmc::NftsmcGains::for_vehicle
//! [`GftsmcGains::for_vehicle`]: crate::baselines::GftsmcGains::for_vehicle
//!
//! The paper's tuned gains (`NnNftsmcGains::default`) assume a plant with no actuator limits flown at 1 kHz;
//! on a vehicle with bounded rotors, motor lag and a 100 Hz loop they ask for torques the rotors do not have
//! and for bandwidths the rate cannot carry. The rule instead starts from what the vehicle and the rate allow
//! ([`FlightDesign`]):
//!
//! - **motor-lag lead** `g = clamp(τ_m rate / 3, 1, 3)` ([`CascadeGains::motor_lead`]): the cascade makes
//!   the modelled rotors up to three times faster, never faster than three control periods (no lead at all
//!   where the lag is already that short);
//! - **attitude bandwidth** `ω_a = min(rate/4, 0.3 g/τ_m, √(α_max / 0.35 rad))` [rad/s]: `ω_a dt ≤ 0.25`
//!   (a discrete loop with a one-step delay keeps its phase margin), well below the (lead-compensated)
//!   motor lag's corner `g/τ_m`, and no faster than the torque authority can swing the vehicle through a
//!   20° tilt change (`α_max` = the smaller roll/pitch torque at hover over the inertia, [`Authority`]);
//! - **position bandwidth** `ω_p = ω_a / 4` (the cascade's separation);
//! - **observers** (TANH-NTD, `a1 = 1, b1 = 2, a2 = 1, b2 = 2`: bandwidth `√2 R`, damping 0.7) of both loops
//!   at four times the attitude bandwidth, `R = min(2√2 ω_a, 0.3 rate)` (`R dt ≤ 0.3`; lower where the
//!   expected sensing's noise asks, see *Sensing*): they are told the
//!   realised, lagged command, so they can run faster than the loops they serve; the position observer's
//!   estimate reaches the vehicle through the attitude loop, so `ω_a`, not `ω_p`, is what bounds its use;
//! - **commanded-angle differentiator** `R = min(0.3 rate, 30)` (`R dt ≤ 0.3`, as the observers; lower where
//!   the expected sensing's noise asks, see *Sensing*): its lag
//!   adds straight to the attitude loop's, and its `R²` turns the noise of the commanded angles into the
//!   angular-acceleration reference; the attitude loop tracks its filtered angles with half their ramp lag
//!   taken out while the demand is within the limits ([`CascadeGains::attitude_reference_lead`] `= 1/2`);
//! - **the trajectory's tilt apart** ([`CascadeGains::feedforward_filter`] `= min(0.3 rate, 30)`): the tilt
//!   the reference's own acceleration asks (eq. 9–10 with `v = ẍ_d`) enters the attitude reference as it is,
//!   a differentiator of its own at the rate's fastest giving its rate and acceleration, and the
//!   commanded-angle differentiator above filters only the rest, the feedback's share, which carries the
//!   estimate's noise. Only the measured heading's noise reaches the
//!   trajectory's share (times the reference's tilt: none at hover). With one differentiator for both, the
//!   noise budget's `R` (15 on RotorPy's Hummingbird for `ekf-mocap` at 100 Hz, against 30 for a perfect
//!   state) lagged the thrust vector behind every agile turn: measured on RotorPy 3.0 (100 Hz, gains and
//!   estimate `ekf-mocap`, calm, RMS after 2 s), the Hummingbird's 1.5 g circle 95 → 39 mm (INDI 30), the
//!   PX4 SIH fast circle 151 → 24 mm, the brushless Crazyflie's fast circle 425 → 69 mm, figure-eight 70 →
//!   35 mm and min-snap path 75 → 16.5 mm, the Crazyflie's fast circle 54 → 17 mm; on the slow circle at
//!   four times the noise 20.8 → 20.6 mm (the noise does not pass). With one fast differentiator (the
//!   perfect-state design flown under noise) the noise does pass, the reason the budget exists;
//!   `tests/agility.rs` flies a 1 g circle on the rigid body both ways (44 against 145 mm);
//! - **surface and reaching law** per loop of bandwidth `ω`: `β = 1/ω` and `K1 = ω²/γ2`, so that around unit
//!   rates the surface's pole and the reaching rate `βγ2 K1 |ė|^(γ2−1)` are both `ω` (a critically damped
//!   loop); `α = 0.25` (the fast term adds a quarter of the stiffness at an error of 1 m or 1 rad);
//!   exponents `γ1 = 2`, `γ2 = 1.1` (position) and `5/4` (attitude): see *the exponents* below;
//! - **switching term**: a boundary layer `tanh(s/ε)` with `ε = η̂0 / K1` (inside it the switching term
//!   starts with `K1`'s own gain), at least three times the surface's noise for 1 mm / 1 cm/s (1 mrad /
//!   10 mrad/s) sensors; `η̂` per channel from `η̂0` = half its bound `η̂_max` = 0.5 m/s² (position) and 10 %
//!   of `α_max` (attitude), slow adaptation (`λ = 0.01`) with leakage back to `η̂0` (`σ = 0.1/s`);
//! - **network**: `Γ = 1` with σ-modification (0.1/s) and a projection bound of 0.2 g (position) and 20 % of
//!   `α_max` (attitude) on each weight column;
//! - **anti-windup and authority**: the cascade's actuator limits and motor-lag model on
//!   ([`CascadeGains`]), thrust headroom 20 %, adaptation frozen while saturated; the error-driven demand
//!   within a tilt of `min(35°, θ_T)` and the trajectory's own horizontal acceleration on top of it up to
//!   `min(70°, θ_T)` ([`CascadeGains::reference_tilt`]), `θ_T = 0.8 acos(m g / (0.8 U_max))` the tilt the
//!   thrust can hold (70°: a margin to the Euler angles' singularity). The constant 35° cap of before held a
//!   thrust-to-weight-10 Hummingbird to 35° whatever its trajectory asked; a single vehicle-derived cap for
//!   the whole demand (52° on the default vehicle) instead cost 7 of 1000 rigid-body Monte Carlo draws at
//!   1 kHz, which tipped over correcting sim 3's 0.71 m initial error (a tilt of 80°); with the reference
//!   tilt, 300 of those draws converge as before (300/300, steady RMS max 0.89 mm) and the rigid-body sims
//!   of `docs/FLIGHT_RIGID.md` are unchanged to the digits shown (0.505 … 0.233 mm). Measured on RotorPy
//!   3.0 (100 Hz, calm, aerodynamics on, 10 s, RMS after 2 s, the adapter's defaults — the gains for
//!   `ekf-mocap`, a perfect state flown): the Hummingbird's 1 m circle at 0.40 Hz (0.64 g) 1234 mm with the
//!   35° cap, **9.7 mm** now (SE3Control 27.5 mm); the Crazyflie's 0.5 m circle at 0.40 Hz (0.32 g) 9.3 mm
//!   and at 0.50 Hz (**0.50 g**) **18.4 mm** (SE3Control 152 and 312 mm). The Hummingbird at 1.0 g (0.50 Hz)
//!   and 1.55 g (0.62 Hz) was lost then (1.6 m, 2.6 m; SE3Control 93 and 197 mm);
//! - **yaw last, the tilt in the measured heading** ([`CascadeGains::measured_heading`], on; issue 18): eq. 10
//!   is solved with the measured yaw, so the commanded thrust vector is realised whatever the heading error.
//!   What was logged on the lost 1.0 g circle: the start's 45° tilt step and the torque it took left the yaw
//!   torque to the allocation's last priority, the heading drifted 40–80° off its (constant) reference, and
//!   eq. 10 in the reference heading then pointed the thrust up to 80° away from where the position loop
//!   wanted it — the error grew to metres instead of the lag. With the tilt in the measured heading a heading
//!   that cannot follow (a turn beyond the yaw torque, or torque given to roll and pitch) lags while the
//!   position holds (and the commanded-angle differentiator turns with the measured heading, so a yawing
//!   vehicle's tilt is no lagged rotation: the PX4 SIH forward-yaw figure-eight at 1.6 × its yaw authority
//!   flies at 186 mm, largest 0.27 m (gains for `ekf-mocap` with the sensing margin; 43 mm, largest 71 mm,
//!   with the trajectory's tilt apart), where it was lost at 0.69 m): 1.0 g 1589 → **21.8 mm**, the slow circles and the gusty forward-yaw circle unchanged
//!   to the digits measured (1.22, 1.19, 5.29 mm). Before the allocation's envelope was RotorPy's (next
//!   item) 1.55 g still failed (413 mm);
//! - **the X frame's spins** ([`crate::mixer`]): RotorPy's and PX4's X quadrotors spin front-left clockwise;
//!   ours had the plus frame's spins, the yaw mirror image, so the cascade bounded its commands into an
//!   envelope that was not the vehicle's and, at the edge of the authority, sent commands that asked a RotorPy
//!   rotor for negative thrust (239 of 1000 steps at 1.55 g still touch a rotor limit, now as real
//!   saturation). With both: 1.55 g **128 mm** (SE3Control 197 mm; with the heading's turn and the sensing
//!   margin 27.5 mm at 1.0 g and 100.5 mm at 1.55 g; with the trajectory's tilt apart 10.4 and 41.5 mm;
//!   that tilt unfiltered (below), 5.7 and 11.7 mm; today, with the position surface's `γ2 = 1.1`, 6.4 and 13.1 mm —
//!   INDI 20.5 and 31.0 mm: `docs/FLIGHT_AGILITY.md`). What is still not the best a flight
//!   stack does: the attitude loop tracks Euler angles (a body-frame reduced-attitude variant, tried, flew
//!   1.55 g at 1.1 m and was dropped), so past ≈ 50° of tilt the roll/pitch coupling is left to the observer;
//!   `docs/FLIGHT.md` (*Agile flight*) has the whole sweep and where the law loses.
//!   The Hummingbird's 1.5 g circle was lost to INDI (38.6 against 30.4 mm under `ekf-mocap`) with a steady
//!   outward radial offset (perfect state, 100 Hz: 29 mm radial, 11 mm along the path; at 500 Hz 36 mm) that
//!   moved with the position loop's stiffness but not with the observers' bandwidths. Its cause was the
//!   trajectory's share of the tilt passing through its differentiator's *angle*: a critically damped
//!   filter with a ramp lag `T = a2 b2 / (a1 b1 R)` (33 ms at `R = 30`), half of it taken out by the lead, so
//!   the thrust direction ran ≈ 17 ms, 3.6° of the 3.8 rad/s turn, late — about 0.9 m/s² of the 14.7 m/s²
//!   centripetal demand in the wrong direction, which the position loop near its bandwidth could only answer
//!   with the radial offset. That share is computed from the clean reference, so it now goes in unfiltered
//!   (its differentiator kept for its rate and acceleration, there being no jerk in a [`Reference`](crate::Reference)): the
//!   1.5 g circle 38.6 → 10.9 mm under `ekf-mocap`, 31.3 → 10.6 mm with a perfect state, 44.8 → 8.9 and
//!   37.7 → 7.8 mm at 500 Hz (INDI 30.4, 30.0, 18.5 at 500 Hz with a perfect state), and every agile cell
//!   of the study a little or much better (`docs/FLIGHT_STUDY.md`). A stiffer separation `ω_p = ω_a / 3`,
//!   tried before this was found, bought part of that (25.8 mm) at the cost of the noise tolerance and was not
//!   kept.
//!
//! **Sensing** ([`FlightDesign::with_sensing`]; [`FlightDesign::new`] and every `for_vehicle` design for
//! [`DEFAULT_PRESET`], an EKF fusing motion capture with the IMU, see [`crate::noise`]; `SensorNoise::none()`
//! designs for a perfect state). With `σ_p, σ_v, σ_a, σ_r` the sensing's total standard deviations per
//! sample ([`SensorNoise::total`]) at the control period `dt`, each times the **margin** 4 (below):
//!
//! - **observers**: a tanh observer of bandwidth `ω` fed white rate noise `σ` gives an estimate whose noise
//!   is `σ √(ω³ dt / 4ζ)` (linearised, `ζ = 0.71`); each loop's observer bandwidth is at most the one that
//!   keeps it within half the loop's own (equivalent-control) noise `σ^(2−γ2) / (βγ2)` — the velocity noise
//!   bounds the position observer, the rate noise the attitude observer; the position observer raised again
//!   to `2 ω_a` (the model error's floor, below) as far as the attitude loop's demand allows (next item);
//! - **the attitude loop's demand**: the commanded-tilt noise `σ_u / g` (below) reaches the angular
//!   acceleration the attitude loop asks through its `K1` and the differentiator's `2R²`; the floor may
//!   raise the position observer only while `(K1_a + 2R²) σ_u / g ≤ 0.2 α_max`. Beyond ≈ 0.4 the rotors
//!   saturate on the noise's tails (RotorPy's Hummingbird, 100 Hz, on its 0.2 Hz circle: saturated in
//!   53–67 % of the steps), the allocation's priorities give up collective thrust and the flight is lost;
//! - **commanded-angle differentiator**: the position loop's output noise `σ_u` (its own part, the
//!   observer's, `K1 σ_p`) is a tilt noise `σ_u / g`, which the differentiator's `ż2` passes with the gain
//!   `2R²` into the attitude loop's feedforward: `R` at most `√(0.025 α_max g / 2σ_u)` (a quarter of the
//!   attitude `η̂` bound), never below `ω_a/√2` (its bandwidth at least the loop's);
//! - **boundary layers**: three times the surface's noise for the larger of the sensing and the floor above;
//! - **the margin** (`SENSING_MARGIN` = 4): every budget above is computed for estimate errors four times
//!   what the sensing states, so that an estimate worse than announced degrades smoothly. Designed for the
//!   stated errors alone, RotorPy's Hummingbird on its 0.2 Hz circle (100 Hz, gains for `ekf-mocap`) flew
//!   1.1 / 4.4 mm at ×0 / ×1 and was **lost from ×2 on** (≈ 250 mm, a cliff; designed for ×2: 3.9 / 6.9 /
//!   15.7 / 170 mm at ×1–×4, the cliff moved to ×4). With the margin: 1.8 / 3.9 / 7.1 / 35 mm at ×0 / ×1 /
//!   ×2 / ×4 (Crazyflie 3.3 / 5.9 / 17.7 mm at ×0 / ×1 / ×4, was 1.4 / 4.3 / 37; PX4 SIH 13.7 / 15.5 / 38.8,
//!   was 11.1 / 17.2 / 35): a perfect state pays 1–2 mm, the announced noise about nothing, four times it
//!   is flown. Beyond four times the stated errors the rule promises nothing. The rigid-body Monte Carlo
//!   under `ekf-mocap` (1000 draws, `examples/sensing_study.rs nn-nftsmc 1000 0.01 --default-study --noise
//!   ekf-mocap`): 100 Hz 1000/1000 on seeds 2022 and 7 (median 5.6 mm, worst 10.4 / 12.4 mm with the
//!   trajectory's tilt apart, 9.9 / 18.2 before it; without the margin 1000/1000, median 4.9 mm, worst
//!   8.0 mm, seed 2022), 1 kHz 1000/1000 (median 3.8 mm, worst 5.0 mm).
//!
//! The mechanism this fixes (measured, issue 18): velocity noise alone, `σ_v = 2 cm/s`, made the
//! perfect-state design converge in 5 of 40 rigid-body draws at 100 Hz (median steady RMS 66 mm; PID and
//! SE(3) 37/40, 15 mm). Neither the network (learning off: 5/40) nor the switching gain (`η̂` off: 2/40)
//! was the cause; the position observer at `R = 30` (bandwidth 42 rad/s) and the differentiator at
//! `R = 30` were: the observer's estimate turned the velocity noise into ≈ 0.3 m/s² of commanded
//! acceleration, and `ż2`'s `2R²` = 1800 turned the resulting tilt noise into angular-acceleration
//! demands near the torque authority. The differentiator alone at `R = 10`: 40/40 (3.7 mm); the observer
//! alone at `R = 7`: 35/40. The rule at 100 Hz for the default vehicle and the default sensing: position
//! observer `R = 21.2` (its noise budget alone: 11.6, see the floor below), attitude observer 29.4,
//! differentiator 10.6.
//!
//! | sims 2 / 3, rigid body, steady RMS \[mm\] (`tests/flight_gains.rs`) | noise ×0 | ×1 | ×2 | ×3 | ×4 | perfect-state design at ×1 |
//! |---|---|---|---|---|---|---|
//! | sim 2, 100 Hz | 1.6 | 5.3 | 9.3 | 13.7 | 18.8 | 157 |
//! | sim 3, 100 Hz | 1.9 | 5.3 | 10.2 | 15.1 | 20.6 | 25.7 |
//! | sim 2, 500 Hz | 0.87 | 4.2 | 7.5 | 12.5 | 19.4 | 29.0 |
//! | sim 3, 500 Hz | 0.95 | 3.2 | 5.8 | 8.7 | 11.9 | 5.8 |
//!
//! (with the margin; `NNFTSMC_PRINT=1 cargo test --release -p nnftsmc-core --test flight_gains
//! the_sensing_design -- --nocapture` prints them. Before it: sim 2 at 100 Hz 1.0 / 4.6 / 8.7 / 13.8 / 21.0, sim 3
//! 1.25 / 4.9 / 9.5 / 15.0 / 21.0, sim 2 at 500 Hz 0.50 / 3.3 / 7.0 / 14.3 / 21.6, sim 3 0.51 / 2.6 / 5.2 / 8.2 /
//! 11.6. Noise ×k: `ekf-mocap` with every standard deviation times k, seed 7; before the observer floor: sim 2 at
//! 100 Hz 2.5 / 4.9 / 9.1 / 13.4 / 17.8 mm, sim 3 1.9 / 5.0 / 9.6 / 14.5 / 19.3). The cost on a perfect state:
//! sim 2 at 100 Hz 0.50 → 1.0 mm, sim 3 0.70 → 1.25 mm (the slower observer rejects the disturbances less); the
//! perfect-state design is still [`FlightDesign::with_sensing`] with `SensorNoise::none()`, and
//! `simulate` designs for the run's own noise (none: the perfect-state gains — the rigid-body sims of
//! `docs/FLIGHT_RIGID.md` unchanged to the digits shown).
//!
//! **The position observer's floor** (`2 ω_a`, the ±30 % mass class). With the noise budget alone the
//! position observer at 100 Hz ran at `R = 11.6` (bandwidth 16.5 rad/s, 1.1 `ω_a`), and the rigid-body
//! Monte Carlo under `ekf-mocap` (1000 draws, seed 2022) converged in 983 (98.3 %): the 17 misses were all
//! 24–30 % lighter than the nominal vehicle with the roll or pitch inertia 15–30 % above it, none diverged,
//! 2.3–11 cm of steady error. What they fly (`examples/sensing_study.rs --trace`): a ±45° roll or pitch
//! limit cycle at ≈ 2 Hz, the commanded angle bang-bang between the ±35° tilt limits and the torque at the
//! rotors' limits, the position error only ±5 cm. The mechanism: on a vehicle lighter than the model the
//! thrust the law commands gives `m0/m − 1` (up to +43 %) more acceleration than it expects, a disturbance
//! proportional to the command that the position observer must cancel; lagging at 16.5 rad/s, near the
//! attitude loop's own 15 rad/s, its estimate of that share arrives late and the loop's gain is up to 1.43×
//! the design's, while the heavier roll or pitch axis (inertia up to +30 %) is slower than designed — the
//! cascade's separation shrinks to about 2 and the loop cycles. Measured on the 17 draws: the position
//! observer at `R = 14 / 17 / 21 / 25` converges 4 / 13 / 16 / 17 of them (199–200 of the first 200 draws);
//! a faster differentiator (`R = 20, 30`) none (more noise into the attitude loop); the position loop at
//! `ω_a / 6` 17 of 17 but a median steady error of 5.8 mm. The rule keeps the observer at least at `2 ω_a`
//! (`R = 21.2` at 100 Hz on the default vehicle): **999/1000 (99.9 %)** on seed 2022 (median 4.9 mm, the
//! miss at 2.9 cm) and 999/1000 on seed 7 (median 4.9 mm). At `2.5 ω_a` both seeds converge 1000/1000, but
//! sim 2 at four times the design's noise more than doubles from ×3 to ×4 (19.0 → 38.3 mm: the observer's
//! own noise); `2 ω_a` is the floor that keeps the growth in proportion. A floor never changes the design
//! for a perfect state (its noise budget is unbounded). Unbounded, the floor cost RotorPy's Hummingbird its
//! flight at twice the default noise (designed for it: 642 mm, against 8.0 mm before; the observer at
//! `R = 30` put the attitude loop's demand at 0.41 `α_max`): the demand's share above caps it (on the
//! Hummingbird at 100 Hz, `R = 27.5` for `ekf-mocap`, the noise budget's 14.7 from twice its noise on; on the
//! default rigid-body vehicle the floor's share is 0.07, so the cap does not bind).
//!
//! What decided the numbers (rigid-body plant, Set A at 1 kHz unless said; the Monte Carlo class of
//! `docs/RELIABILITY.md`, ±30 % mass and inertia, noise 1 mm, 5 mm/s, 1 mrad, 5 mrad/s; 200 draws):
//!
//! | change (from the rule above) | sims 2–3 steady-state RMS | Monte Carlo converged |
//! |---|---|---|
//! | motor-lag bound `0.5/τ_m` (ω_a = 21 rad/s), observers at `2 ω_a`, differentiator `R = 60`, `η̂0` = 10 % | 0.6–0.8 mm | 87 % (lighter vehicles: attitude limit cycle at the torque limit, and the differentiator's noise) |
//! | `0.3/τ_m` (ω_a = 15 rad/s), observers at `2 ω_a`, `R = 60` | 1.2–1.6 mm | 98.5 % |
//! | and the differentiator at `R = 30`, the attitude observer at `4 ω_a` | 1.3–1.9 mm | 97 % |
//! | and the position observer at `4 ω_a` too | 0.9–1.3 mm | 100 % |
//! | and `η̂0` = half the bound, `ε = η̂0/K1` | 0.55–0.86 mm (1 kHz, 200 Hz, 100 Hz) | 99.5 % |
//! | and the motor-lag lead (ω_a = 21 rad/s at 1 kHz; none at 100 Hz) | 0.25–0.80 mm | 100 % (median 0.72 mm) |
//! | and the attitude reference `z1 + T z2/2` while the demand is not cut (the rule) | 0.18–0.70 mm | 100 % (median 0.72 mm) |
//!
//! The lead and the reference lead are what fly the Crazyflie (72 ms motors) in RotorPy: its 0.5 m circle at
//! 100 Hz had a 6.5 mm RMS error without the motor lead (attitude bandwidth 4.2 rad/s), 1.9 mm with it
//! (10 rad/s; SE3Control: 6.2 mm) and 0.97 mm with half the differentiator's lag taken out of the reference
//! while the demand is within the limits (taken out also while it is cut, the Hummingbird's circle in a
//! constant wind at 100 Hz left the trajectory by 0.5 m at the wind's onset).
//! The alternatives measured on the way, none adopted: the unfiltered commanded angles as the reference
//! (0.8–1.0 mm there, but the Hummingbird's circle with a forward-facing yaw in gusts at 100 Hz went from 2.7
//! to 38 mm, and the Monte Carlo median from 0.7 to 2.0 mm: it carries the sensor noise and the position
//! loop's saturated flips); the same with eq. 10 in the measured heading and the filtered angles while the
//! demand is cut (every Crazyflie cell passed, but the Hummingbird's gusty forward-yaw circle at 200 Hz went to
//! 97 mm and its raw step in a constant wind at 100 Hz flew 3.4 m off); the whole ramp lag taken out
//! (`c = 1`: that gusty forward-yaw circle at 100 Hz 280 mm; with the measured heading too, the raw step in a
//! constant wind 0.4 m off); an acceleration-limited
//! differentiator (the raw step 0.3 → 5.4 mm, or a divergence at half the authority).
//!
//! With the paper's `η̂0` of 10 % the adaptive law is inert at these noise levels (its leakage outweighs
//! `λ |s| |ė|^(γ2−1)`), and the switching term added little gain near the surface.
//!
//! The exponents are the recorded choice with the largest effect on low rates: with the paper's
//! `γ2 = 5/3` the equivalent control's `sig^(1/3)(ė)` has an unbounded gain at `ė = 0`, which a 100 Hz
//! loop with motor lag turns into a limit cycle; `γ2 = 5/4` keeps the nonsingular terminal structure with a
//! gain that grows only as `|ė|^(−1/4)`. In the position loop that growth was still the slowest mode of the law
//! (issue 18): every term of `ṡ` carries `|ė|^(γ2−1)`, so once a large error has been flown out and the vehicle
//! approaches slowly (`s ≈ e`, `ė` of millimetres per second) the reaching rate falls to `ω |ė|^(1/4)` — 0.18 ω
//! at 1 mm/s — while the equivalent control's damping `(βγ2)⁻¹ |ė|^(−1/4)` grows by as much, an overdamped crawl
//! whose slow pole `≈ K1 βγ2 |ė|^(1/4)` keeps slowing as it closes. Logged on RotorPy's Hummingbird after a raw 1
//! m step (100 Hz, the default design flown with a perfect state): the error along x 1.64, 0.47, 0.20, 0.11 mm at
//! 2, 3, 4, 5 s (RMS of ‖e‖ after 2 s 0.60 mm against INDI's 0.08 mm; every step cell of the full grid's
//! Hummingbird was lost to INDI). With `γ2 = 1.1` the rate's factor is `|ė|^(1/10)` (0.50 at 1 mm/s, 0.40 at 0.1
//! mm/s): the error along x is 0.40 mm at 2 s and below 0.005 mm at 3 s (RMS after 2 s 0.081 mm), the position
//! loop's own noise `σ^(2−γ2)/γ2` is lower for every σ below 0.4 m/s, and the surface keeps `1 < γ2 < γ1`. What it
//! costs: the terminal stiffness at millimetre errors is lower, so slow circles with a perfect state, turbulence
//! and the agility sweep's flights are 10–45 % higher (the 1.55 g circle 11.7 → 13.1 mm, INDI 31.0; min-snap at 3
//! m/s 12.7 → 15.0 mm, INDI 28.5; `docs/FLIGHT_STUDY.md` and `docs/FLIGHT_AGILITY.md`), and the rigid-body Monte
//! Carlo under `ekf-mocap` at 100 Hz converges in 999 of 1000 draws, not 1000 (`docs/RELIABILITY.md`); the rigid
//! body's torque total variation fell 2–9× (`docs/FLIGHT_RIGID.md`). The attitude loop's tail is short at its
//! bandwidth and keeps `5/4`: `1.1` there too lowered the slow circles with a perfect state by up to 30 % but
//! raised the Hummingbird's 1.5 g circle by 13–19 % and its step after 2 s to 0.097 mm, above INDI's.

use crate::cascade::CascadeGains;
use crate::error::{self, Error, Result};
use crate::mixer::Authority;
use crate::noise::{SensorNoise, DEFAULT_PRESET};
use crate::observer::TanhGains;
use crate::params::QuadrotorParams;
use crate::surface::SurfaceGains;
use crate::{math, Real, Vec3};

/// Tilt change [rad] the attitude bandwidth must be able to make with the torque authority (20°).
const AUTHORITY_TILT: Real = 0.35;
/// Largest tilt of the error-driven demand [rad] (35°, the cascade's default; module docs).
const MAX_TILT: Real = 35.0 * math::PI / 180.0;
/// Largest tilt a trajectory's own acceleration may take the vehicle to [rad] (70°: 20° of margin to the
/// Euler angles' singularity at 90°); below it the vehicle's thrust decides (module docs).
const MAX_REFERENCE_TILT: Real = 70.0 * math::PI / 180.0;
/// `γ1` of the flight surfaces, and `γ2` of the position and the attitude surface (module docs).
const GAMMA1: Real = 2.0;
const POSITION_GAMMA2: Real = 1.1;
const ATTITUDE_GAMMA2: Real = 1.25;
/// Share of the commanded-angle differentiator's ramp lag taken out of the attitude reference (module docs).
const REFERENCE_LEAD: Real = 0.5;
/// Largest motor-lag lead (module docs).
const MAX_LEAD: Real = 3.0;
/// `η̂0` as a share of its bound (module docs).
pub(crate) const ETA_START: Real = 0.5;
/// Observer bandwidths as multiples of the attitude bandwidth (module docs).
const POSITION_OBSERVER: Real = 4.0;
const ATTITUDE_OBSERVER: Real = 4.0;
/// The least position observer bandwidth as a multiple of the attitude bandwidth, whatever the noise budget
/// asks, within [`DEMAND_NOISE_SHARE`] (module docs, *Sensing*, the position observer's floor: the ±30 % mass
/// class).
const POSITION_OBSERVER_FLOOR: Real = 2.0;
/// The attitude loop's noise-driven angular-acceleration demand (its `K1` and the differentiator's `2R²` on the
/// commanded-tilt noise) the position observer's floor may raise, as a share of the torque authority `α_max`
/// (module docs, *Sensing*: on RotorPy's Hummingbird the flights were lost from ≈ 0.4 on).
const DEMAND_NOISE_SHARE: Real = 0.2;
/// The rule designs for estimate errors this many times the sensing's standard deviations and biases (module
/// docs, *Sensing*, the margin): an estimate worse than announced degrades the tracking smoothly instead of
/// past a cliff.
const SENSING_MARGIN: Real = 4.0;
/// Sensor noise the boundary layer is sized for at least: position [m], velocity [m/s], angle [rad], rate
/// [rad/s] (the expected sensing raises it, never lowers it).
const NOISE: [Real; 4] = [1e-3, 1e-2, 1e-3, 1e-2];
/// Noise budget of a disturbance observer: its estimate's noise at most this share of the loop's own
/// (the equivalent control's) noise (module docs).
const OBSERVER_NOISE_SHARE: Real = 0.5;
/// Noise budget of the commanded-angle differentiator: the angular-acceleration reference's noise at most
/// this share of the torque authority `α_max` (a quarter of the attitude `η̂` bound, module docs).
const DIFFERENTIATOR_NOISE_SHARE: Real = 0.025;
/// Damping of the linearised tanh law with the rule's shape (`a2 b2 / (2 √(a1 b1))`).
const TANH_DAMPING: Real = core::f64::consts::FRAC_1_SQRT_2 as Real;

/// A law's flight rule: its gains designed from the nominal vehicle, the control rate and the expected state
/// estimate, where its defaults (the paper's, or a peer's own) are tuned for another vehicle and rate.
/// Implemented beside each law: for the cascades that share [`FlightDesign`] (NN-NFTSMC, NFTSMC, GFTSMC)
/// and for PX4's and INDI's own rules; the registry's table of laws names each kind's rule in its `flight`
/// column, the one list of the kinds that have one ([`crate::registry::FLIGHT_RULED`]).
pub trait FlightRule: Sized {
    /// Flight gains for the vehicle `params` at the control rate `rate_hz` \[Hz\] with the expected state
    /// estimate `sensing` (a rule that does not use it still checks it).
    ///
    /// # Errors
    /// [`Error`] naming `rate` (not positive and finite), a parameter of [`QuadrotorParams::validate`] or
    /// [`SensorNoise::validate`], or the rotor speed the vehicle lacks for the rule's authority.
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self>;

    /// [`FlightRule::for_vehicle_sensing`] for the default expected sensing ([`DEFAULT_PRESET`]).
    ///
    /// # Errors
    /// As [`FlightRule::for_vehicle_sensing`].
    fn for_vehicle(params: &QuadrotorParams, rate_hz: Real) -> Result<Self> {
        Self::for_vehicle_sensing(params, rate_hz, &default_sensing())
    }
}

/// What the rule derives from the vehicle and the rate, before it becomes gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightDesign {
    /// Control rate \[Hz\].
    pub rate: Real,
    /// The nominal vehicle's authority.
    pub authority: Authority,
    /// Smaller roll/pitch angular acceleration at hover, `τ_max / J` [rad/s²].
    pub angular_acceleration: Real,
    /// Attitude loop bandwidth `ω_a` [rad/s].
    pub attitude_bandwidth: Real,
    /// Position loop bandwidth `ω_p` [rad/s].
    pub position_bandwidth: Real,
    /// Largest tilt of the error-driven demand \[rad\].
    pub max_tilt: Real,
    /// Largest tilt with the trajectory's own acceleration on top \[rad\]
    /// ([`CascadeGains::reference_tilt`]).
    pub reference_tilt: Real,
    /// The motor-lag lead `g` ([`CascadeGains::motor_lead`]).
    pub motor_lead: Real,
    /// The expected sensing the design is for: total standard deviation per sample of position \[m\],
    /// velocity [m/s], attitude \[rad\] and attitude rate [rad/s] ([`SensorNoise::total`]).
    pub sensing: [Real; 4],
    /// Position observer bandwidth [rad/s] (`√2 R`, before `R dt ≤ 0.3`).
    pub position_observer: Real,
    /// Attitude observer bandwidth [rad/s] (`√2 R`, before `R dt ≤ 0.3`).
    pub attitude_observer: Real,
    /// The commanded-angle differentiator's `R` [1/s].
    pub differentiator: Real,
    /// The reference attitude's differentiator's `R` [1/s] ([`CascadeGains::feedforward_filter`]).
    pub feedforward_differentiator: Real,
}

impl FlightDesign {
    /// The design for `params` (the nominal vehicle) flown at `rate` \[Hz\] with the default expected sensing
    /// ([`DEFAULT_PRESET`], an EKF fusing motion capture with the IMU; see [`FlightDesign::with_sensing`]).
    ///
    /// # Errors
    /// [`Error`] naming `rate` (not positive and finite), a parameter of [`QuadrotorParams::validate`], or
    /// `rotor_speed_max` / `rotor_speed_min` when the rotors give no authority at hover ([`Authority::new`]).
    pub fn new(params: &QuadrotorParams, rate: Real) -> Result<Self> {
        Self::with_sensing(params, rate, &default_sensing())
    }

    /// The design for `params` flown at `rate` \[Hz\] with the state estimate `sensing` (its standard
    /// deviations; the seed is not used): the observers and the commanded-angle differentiator within the
    /// noise budgets of the module docs. [`SensorNoise::none`] gives the design for a perfect state.
    ///
    /// # Errors
    /// As [`FlightDesign::new`], or a noise parameter of [`SensorNoise::validate`].
    pub fn with_sensing(
        params: &QuadrotorParams,
        rate: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        error::positive("rate", rate)?;
        sensing.validate()?;
        let authority = Authority::new(params)?;
        let angular_acceleration =
            (authority.torque.x / params.inertia.x).min(authority.torque.y / params.inertia.y);
        // The lead makes the modelled rotors up to MAX_LEAD times faster, never faster than 3 control periods.
        let motor_lead = (params.motor_time_constant * rate / 3.0).clamp(1.0, MAX_LEAD);
        let attitude_bandwidth = (0.25 * rate)
            .min(0.3 * motor_lead / params.motor_time_constant)
            .min(math::sqrt(angular_acceleration / AUTHORITY_TILT));
        // The thrust left after the headroom must hold the weight at the largest tilt, with a margin.
        let headroom = CascadeGains::default().thrust_headroom;
        let lift = params.hover_thrust() / (authority.thrust_max * (1.0 - headroom));
        if lift >= 1.0 {
            return Err(Error::OutOfRange {
                name: "rotor_speed_max",
                value: params.rotor_speed_max,
                rule: "the rotors must lift the weight with the thrust headroom: 0.8 * 4 b rotor_speed_max^2 > m g",
            });
        }
        let authority_tilt = 0.8 * math::acos(lift);
        let max_tilt = MAX_TILT.min(authority_tilt);
        let reference_tilt = MAX_REFERENCE_TILT.min(authority_tilt);
        let position_bandwidth = attitude_bandwidth / 4.0;
        let dt = 1.0 / rate;
        let noise = sensing.total().map(|sigma| SENSING_MARGIN * sigma);
        // The loops' own (equivalent-control) noise from the rate channel: (βγ2)⁻¹ σ^(2−γ2), β = 1/ω.
        let own = |bandwidth: Real, sigma: Real, gamma2: Real| {
            bandwidth / gamma2 * math::powf(sigma, 2.0 - gamma2)
        };
        let position_own = own(position_bandwidth, noise[1], POSITION_GAMMA2);
        let attitude_own = own(attitude_bandwidth, noise[3], ATTITUDE_GAMMA2);
        let attitude_observer = (ATTITUDE_OBSERVER * attitude_bandwidth).min(observer_noise_bound(
            noise[3],
            attitude_own,
            dt,
        ));
        // For a position observer of bandwidth `bw`: the position loop's output noise (own part, observer,
        // K1 on the position noise) is commanded-tilt noise σ_u / g, which the differentiator's ż2 passes
        // with the gain 2 R² and the attitude loop with its K1: the differentiator's R and the attitude
        // loop's noise-driven angular-acceleration demand (module docs, *Sensing*).
        let position_k1 = reaching_gain(position_bandwidth, POSITION_GAMMA2);
        let attitude_k1 = reaching_gain(attitude_bandwidth, ATTITUDE_GAMMA2);
        // Never slower than the attitude loop it feeds (bandwidth √2 R ≥ ω_a): its lag adds to the loop's.
        let fastest = (0.3 * rate).min(30.0);
        let through = |bw: Real| {
            let observer = observer_noise(noise[1], bw.min(0.3 * rate * SQRT_2), dt);
            let output_noise = math::sqrt(
                position_own * position_own
                    + observer * observer
                    + (position_k1 * noise[0]) * (position_k1 * noise[0]),
            );
            let tilt_noise = output_noise / params.gravity;
            let mut differentiator = fastest;
            if tilt_noise > 0.0 {
                differentiator = math::sqrt(
                    DIFFERENTIATOR_NOISE_SHARE * angular_acceleration / (2.0 * tilt_noise),
                )
                .max(attitude_bandwidth / SQRT_2)
                .min(fastest);
            }
            let demand = (attitude_k1 + 2.0 * differentiator * differentiator) * tilt_noise;
            (differentiator, demand)
        };
        // The noise budget lowers the position observer; the model error's floor raises it again, to at
        // most the bandwidth whose noise keeps the attitude loop's demand within its share of the authority.
        let noise_bound = observer_noise_bound(noise[1], position_own, dt);
        let full = POSITION_OBSERVER * attitude_bandwidth;
        let floor = POSITION_OBSERVER_FLOOR * attitude_bandwidth;
        let budget = DEMAND_NOISE_SHARE * angular_acceleration;
        let mut position_observer = full.min(noise_bound);
        if position_observer < floor {
            if through(floor).1 <= budget {
                position_observer = floor;
            } else if through(position_observer).1 < budget {
                // the demand grows with the bandwidth: bisect between the noise bound and the floor
                let (mut lo, mut hi) = (position_observer, floor);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if through(mid).1 <= budget {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                position_observer = lo;
            }
        }
        let (differentiator, _) = through(position_observer);
        // The reference's own attitude carries no estimate noise (only the measured heading's, times the
        // reference's tilt; module docs): as fast as the rate allows whatever the sensing.
        let feedforward_differentiator = fastest;
        Ok(Self {
            rate,
            authority,
            angular_acceleration,
            attitude_bandwidth,
            position_bandwidth,
            max_tilt,
            reference_tilt,
            motor_lead,
            sensing: noise,
            position_observer,
            attitude_observer,
            differentiator,
            feedforward_differentiator,
        })
    }

    /// The observer gain `R` for the bandwidth `bandwidth` (`√2 R` with the default shape), within `R dt ≤ 0.3`.
    fn observer(&self, bandwidth: Real) -> TanhGains {
        TanhGains {
            r: (bandwidth / math::sqrt(2.0)).min(0.3 * self.rate),
            ..TanhGains::default()
        }
    }

    /// The cascade's part: limits on, motor lag modelled, the differentiator as fast as the rate allows.
    pub fn cascade(&self) -> CascadeGains {
        CascadeGains {
            max_tilt: self.max_tilt,
            attitude_filter: TanhGains {
                r: self.differentiator,
                ..TanhGains::default()
            },
            actuator_limits: true,
            motor_lag: true,
            motor_lead: self.motor_lead,
            attitude_reference_lead: REFERENCE_LEAD,
            reference_tilt: self.reference_tilt,
            measured_heading: true,
            feedforward_filter: self.feedforward_differentiator,
            ..CascadeGains::default()
        }
    }

    /// Surface, `K1` and boundary layer of the loop `l`.
    pub(crate) fn surface(&self, l: &LoopDesign) -> (SurfaceGains, Real, Real) {
        let beta = 1.0 / l.bandwidth;
        let k1 = reaching_gain(l.bandwidth, l.gamma2);
        let value_noise = l.noise[0].max(self.sensing[l.channel]);
        let rate_noise = l.noise[1].max(self.sensing[l.channel + 1]);
        let surface_noise = value_noise + beta * math::powf(rate_noise, l.gamma2);
        let layer = (ETA_START * l.eta_max / k1).max(3.0 * surface_noise);
        (
            SurfaceGains {
                alpha: Vec3::repeat(0.25),
                beta: Vec3::repeat(beta),
                gamma1: GAMMA1,
                gamma2: l.gamma2,
            },
            k1,
            layer,
        )
    }

    /// The position and the attitude loop.
    pub(crate) fn loops(&self, gravity: Real) -> [LoopDesign; 2] {
        let a = self.angular_acceleration;
        [
            LoopDesign {
                bandwidth: self.position_bandwidth,
                gamma2: POSITION_GAMMA2,
                observer: self.observer(self.position_observer),
                channel: 0,
                eta_max: 0.5,
                weight_bound: 0.2 * gravity,
                noise: [NOISE[0], NOISE[1]],
            },
            LoopDesign {
                bandwidth: self.attitude_bandwidth,
                gamma2: ATTITUDE_GAMMA2,
                observer: self.observer(self.attitude_observer),
                channel: 2,
                eta_max: 0.1 * a,
                weight_bound: 0.2 * a,
                noise: [NOISE[2], NOISE[3]],
            },
        ]
    }
}

/// `K1 = ω²/γ2` of a loop of bandwidth `bandwidth` [rad/s] and exponent `gamma2`: around unit rates its
/// reaching rate `βγ2 K1 |ė|^(γ2−1)` is `ω` (module docs, *surface and reaching law*); the noise budget and
/// [`FlightDesign::surface`] both read it.
fn reaching_gain(bandwidth: Real, gamma2: Real) -> Real {
    bandwidth * bandwidth / gamma2
}

/// The default expected sensing of the rule ([`DEFAULT_PRESET`]).
pub(crate) fn default_sensing() -> SensorNoise {
    // the preset table always holds the default
    SensorNoise::preset(DEFAULT_PRESET).unwrap_or_default()
}

/// `√2`: the bandwidth of the tanh law per unit `R` with the rule's shape.
const SQRT_2: Real = core::f64::consts::SQRT_2 as Real;

/// The noise [loop unit/s²] of a tanh observer's estimate of bandwidth `bandwidth` fed white rate noise of
/// `sigma` per sample of `dt`: the linearised estimate responds with `ω² s / (s² + 2ζω s + ω²)`, whose noise
/// variance is `ω³ σ² dt / (4ζ)`.
fn observer_noise(sigma: Real, bandwidth: Real, dt: Real) -> Real {
    sigma * math::sqrt(bandwidth * bandwidth * bandwidth * dt / (4.0 * TANH_DAMPING))
}

/// The largest observer bandwidth whose estimate's noise ([`observer_noise`]) stays within
/// [`OBSERVER_NOISE_SHARE`] of the loop's own noise `own` (unbounded without noise).
fn observer_noise_bound(sigma: Real, own: Real, dt: Real) -> Real {
    if sigma <= 0.0 {
        return Real::INFINITY;
    }
    let budget = OBSERVER_NOISE_SHARE * own;
    math::powf(
        4.0 * TANH_DAMPING * budget * budget / (sigma * sigma * dt),
        1.0 / 3.0,
    )
}

/// What the rule sets for one loop (the laws' rules beside their laws read it).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LoopDesign {
    /// Loop bandwidth [rad/s].
    pub(crate) bandwidth: Real,
    /// `γ2` of its surface.
    pub(crate) gamma2: Real,
    /// Its disturbance observer.
    pub(crate) observer: TanhGains,
    /// Index of its value channel in [`FlightDesign::sensing`] (the rate channel follows).
    channel: usize,
    /// Bound of `η̂` [loop unit / s²].
    pub(crate) eta_max: Real,
    /// Projection bound of each weight column.
    pub(crate) weight_bound: Real,
    /// Sensor noise `(value, rate)` the boundary layer must stay above.
    noise: [Real; 2],
}
