using ClumsyCore;
using Xunit.Abstractions;

namespace Clumsy.Sim.Tests;

/// <summary>The SecurityCheck watchdog's rule (a) on the simulated vehicle, in virtual time.</summary>
public sealed class WatchdogTests(ITestOutputHelper output)
{
    [Fact]
    public void MovementStallsInsideMoveNext_WatchdogZeroesInTime_VehicleStops()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        SimulatedVehicleOptions o = Sim.Realistic(1);
        using var vehicle = new SimulatedVehicle("sim", clock, o);
        var stalling = new StallingMovement { Pilot = vehicle, Clock = clock };

        // A helper participant samples the commanded drive state and the true speed every 1 ms.
        var samples = new List<(long T, double Cmd, double Angle, double Speed)>();
        ClockSignal stop = clock.CreateSignal();
        ClockSignal done = clock.CreateSignal();
        Thread sampler = clock.StartThread("sampler", () =>
        {
            try
            {
                long next = clock.Timestamp;
                do
                {
                    (double v, double a) = vehicle.DObject.Read();
                    samples.Add((clock.Timestamp, v, a, vehicle.ActualSpeed));
                    next += DriveClock.NanosecondsPerMillisecond;
                }
                while (!clock.WaitUntil(next, stop));
            }
            finally
            {
                done.Set();
            }
        });

        DriveTask task = DriveTask.WaitDriveTaskBegin(stalling.Get());
        var ex = Assert.Throws<DriveStoppedException>(() => task.Wait());
        clock.Sleep(Sim.Ms(500));
        stop.Set();
        clock.Wait(done);
        sampler.Join();

        Assert.Equal(StopReason.Watchdog, ex.Reason);
        Assert.Equal(-1, task.stopped_reason);
        Assert.Equal(1, vehicle.WatchdogStops);
        Assert.True(stalling.StallStart > 0);

        var zero = samples.First(s => s.T >= stalling.StallStart && s.Cmd == 0 && s.Angle == 0);
        long allowed = DriveClock.ToNanoseconds(vehicle.Timeout + task.Interval);
        output.WriteLine(FormattableString.Invariant(
            $"stall at {stalling.StallStart / 1e6:0} ms, drive zeroed by {zero.T / 1e6:0} ms (+{(zero.T - stalling.StallStart) / 1e6:0} ms; allowed {allowed / 1e6:0} ms), speed then {zero.Speed:0.0} mm/s; {ex.Message}"));
        Assert.True(zero.T - stalling.StallStart <= allowed, $"zeroed {(zero.T - stalling.StallStart) / 1e6} ms after the stall began");
        Assert.All(samples.Where(s => s.T >= zero.T), s => Assert.Equal((0.0, 0.0), (s.Cmd, s.Angle)));

        // The actual speed then decays to 0, never faster than the braking limit, never growing.
        var after = samples.Where(s => s.T >= zero.T).ToList();
        for (int i = 1; i < after.Count; i++)
        {
            Assert.True(after[i].Speed <= after[i - 1].Speed, "the speed grew after the zeroing");
            double decel = (after[i - 1].Speed - after[i].Speed) / ((after[i].T - after[i - 1].T) / 1e9);
            Assert.True(decel <= o.MaxDeceleration * (1 + 1e-9), $"deceleration {decel}");
        }

        Assert.True(zero.Speed > 400, $"it was moving when zeroed ({zero.Speed} mm/s)");
        Assert.Equal(0.0, after[^1].Speed);
        Assert.Equal(0.0, vehicle.ActualSpeed);
    }

    /// <summary>Drives at 500 mm/s for a few cycles, then blocks inside MoveNext for 2 s.</summary>
    private sealed class StallingMovement : MovementDefinition
    {
        public required DriveClock Clock { get; init; }

        public long StallStart { get; private set; } = -1;

        public IEnumerable<bool> Get()
        {
            PilotBase pilot = ResolvePilot();
            return Bind(pilot, Run(pilot));
        }

        private IEnumerable<bool> Run(PilotBase pilot)
        {
            for (int i = 0; i < 100; i++)
            {
                pilot.DObject.Set(500, 0);
                yield return true;
            }

            pilot.DObject.Set(500, 0);
            StallStart = Clock.Timestamp;
            Clock.Sleep(TimeSpan.FromMilliseconds(2000)); // a movement must never do this
            pilot.DObject.Set(500, 0);                   // the late write is refused
            yield return true;
        }
    }
}
