using System.Collections.Concurrent;
using System.Diagnostics;
using ClumsyCore;
using SerialVehicle;
using Xunit.Abstractions;
using static Clumsy.Serial.Tests.TestSupport;

namespace Clumsy.Serial.Tests;

/// <summary>
/// A real DriveTask on real time drives the simulated controller through a pseudo-terminal pair
/// (socat): the adapter writes to one tty, the controller reads the other. Timing figures are
/// logged; the asserts on them are sanity bounds only (a noisy shared 2-core VM).
/// </summary>
[Collection(PtyTests.Name)]
public sealed class PtyDriveTests(ITestOutputHelper output) : IDisposable
{
    private const int Ticks = 150;

    /// <summary>The controller timeout where it is not under test: long, so a starved host does not trip it.</summary>
    private static readonly SimulatedMotorControllerOptions LongTimeout = new() { Timeout = TimeSpan.FromSeconds(10) };
    private readonly PtyPair _pty = PtyPair.Start();

    public void Dispose() => _pty.Dispose();

    [Fact]
    public void Commands_reach_the_controller_within_the_tick()
    {
        using var sim = new SimulatedMotorController(_pty.B, options: LongTimeout);
        using var motor = new SerialMotorController(_pty.A);
        using var pilot = new SerialPilot { Timeout = TimeSpan.FromSeconds(5) }; // the pilot's watchdog is not under test
        pilot.DObject.AttachOutput(motor);

        var received = new ConcurrentDictionary<int, long>();
        sim.LineReceived += (_, e) =>
        {
            if (e.Frame is { Kind: MotorFrameKind.SetPoint } f)
            {
                received.TryAdd(f.Speed, e.Timestamp);
            }
        };

        var sent = new long[Ticks + 1];
        int arrivedBeforeNextTick = 0;
        IEnumerable<bool> Movement()
        {
            for (int i = 1; i <= Ticks; i++)
            {
                if (i > 1 && received.ContainsKey(100 + i - 1))
                {
                    arrivedBeforeNextTick++; // the previous tick's set-point was at the controller when this tick began
                }

                sent[i] = Stopwatch.GetTimestamp();
                pilot.DObject.Set(100 + i, 0.01);
                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20) });
        task.Wait();
        Assert.True(SpinWait.SpinUntil(() => received.ContainsKey(100 + Ticks), Sanity), $"the last set-point did not arrive; socat:\n{_pty.Log}");

        var latencies = new List<double>();
        for (int i = 1; i <= Ticks; i++)
        {
            Assert.True(received.TryGetValue(100 + i, out long at), $"set-point {i} never arrived");
            latencies.Add(Ms(sent[i], at));
        }

        output.WriteLine($"set-point latency (Set() to the controller reading the line, through socat): {Summary(latencies)}");
        output.WriteLine($"arrived before the next tick began: {arrivedBeforeNextTick} of {Ticks - 1}; tick statistics: {task.Statistics}");
        output.WriteLine($"adapter: {motor.FramesSent} frames sent ({motor.KeepAlivesSent} keep-alives), {motor.AcksReceived} acks, {motor.ErrorsReceived} errors; controller: {sim.State.Frames} frames, {sim.State.Errors} errors");
        Assert.True(latencies.Max() < Sanity.TotalMilliseconds, Summary(latencies));
        Assert.Equal(0L, sim.State.Errors);
        Assert.Equal(10, sim.State.AngleMrad);
    }

    [Fact]
    public void DriveStop_reaches_the_motor_within_a_tick()
    {
        using var sim = new SimulatedMotorController(_pty.B, options: LongTimeout);
        using var motor = new SerialMotorController(_pty.A);
        using var pilot = new SerialPilot { Timeout = TimeSpan.FromSeconds(5) }; // the pilot's watchdog is not under test
        pilot.DObject.AttachOutput(motor);

        var stops = new List<double>();
        for (int run = 0; run < 20; run++)
        {
            DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Cruise(500 + run, TimeSpan.FromSeconds(30)));
            Assert.True(sim.WaitUntil(s => s.Speed == 500 + run, Patience), $"run {run}: the set-point did not arrive");
            long before = Stopwatch.GetTimestamp();
            pilot.DriveStop();
            Assert.True(sim.WaitUntil(s => s.Speed == 0, Sanity), $"run {run}: the zero did not arrive within {Sanity}");
            SimulatedMotorState s = sim.State;
            Assert.Equal(MotorStopCause.Zero, s.StopCause);
            stops.Add(Ms(before, s.StoppedTimestamp));
            Assert.Throws<DriveStoppedException>(() => task.Wait());
        }

        Thread.Sleep(100);
        Assert.Equal(0, sim.State.Speed); // nothing of a stopped task came after its zero
        output.WriteLine($"DriveStop() to the controller's motor at 0: {Summary(stops)} (one tick is 20 ms)");
        Assert.True(stops.Max() < Sanity.TotalMilliseconds, Summary(stops));
    }

    [Fact]
    public void A_write_that_cannot_finish_times_out_and_faults_the_task()
    {
        // Nobody reads the controller's end: socat's buffers and then the tty's fill up, and a write blocks.
        using var motor = new SerialMotorController(_pty.A, options: new SerialMotorControllerOptions { ReadReplies = false });
        using var pilot = new SerialPilot { Timeout = TimeSpan.FromSeconds(5) }; // the pilot's watchdog is not under test
        pilot.DObject.AttachOutput(motor);
        long started = Stopwatch.GetTimestamp();
        TimeoutException? ex = null;
        int frames = 0;
        while (ex is null && Stopwatch.GetElapsedTime(started) < TimeSpan.FromSeconds(60))
        {
            try
            {
                motor.Command(frames++ % 1000, 0);
            }
            catch (TimeoutException e)
            {
                ex = e;
            }
        }

        Assert.NotNull(ex);
        output.WriteLine($"the write timed out after {motor.FramesSent} frames, {Stopwatch.GetElapsedTime(started).TotalSeconds:0.0} s: {ex.Message}");

        // A movement's write now fails the same way, and its DriveTask faults with it.
        IEnumerable<bool> Go()
        {
            pilot.DObject.Set(100, 0);
            yield return true;
        }

        var faulted = Assert.Throws<TimeoutException>(() => DriveTask.WaitDriveTask(pilot.Bind(Go())));
        Assert.Contains("did not finish within 20 ms", ex.Message, StringComparison.Ordinal);
        Assert.Contains("S ", faulted.Message, StringComparison.Ordinal);
    }
}

[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class PtyTests
{
    public const string Name = "pty (timing)";
}
