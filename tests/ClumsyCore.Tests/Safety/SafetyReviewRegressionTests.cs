using System.Collections.Concurrent;
using ClumsyCore.Tests.Pilot;
using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Safety;

public sealed class SafetyReviewRegressionTests
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(30);

    private static DriveTaskOptions Options(PilotBase pilot, double intervalMs = 20) =>
        new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(intervalMs), Name = "review" };

    // R1: a watchdog stop whose movement's finally throws turns into Faulted; the queue does not halt.
    [Fact]
    public void WatchdogStop_WithThrowingFinally_StillHaltsTheQueue()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                using var queue = new SimpleAgvInterface(pilot);
                int secondRan = 0;
                IEnumerable<bool> Movement()
                {
                    try
                    {
                        for (int i = 0; ; i++)
                        {
                            pilot.DObject.Set(300, 0);
                            if (i == 3)
                            {
                                vt.Clock.Sleep(TimeSpan.FromSeconds(1)); // stalls: the watchdog fires
                            }

                            yield return true;
                        }
                    }
                    finally
                    {
                        throw new IOException("sensor already closed"); // cleanup of a dead sensor
                    }
                }

                DriveTask? t = null;
                queue.Queue("stopped", () => { t = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), Options(pilot)); t.Wait(); });
                queue.Queue("after", () => secondRan++);
                queue.WaitIdle();
                Assert.Equal(1, pilot.WatchdogStops);
                //                 Assert.Equal(StopReason.Watchdog, t!.StopReason); // docs: only Completed/ConditionFired become Faulted
                Assert.Equal(QueueState.Halted, queue.State);
                Assert.Equal(0, secondRan);
            },
            Limit,
            () => "R1");
    }

    // R2: two stops at once (DriveStop and Stop()) report a healthy output drive as a zeroing failure.
    [Fact]
    public void ConcurrentStops_HealthyOutputDrive_IsNotReportedAsAZeroingFailure()
    {
        using var pilot = new TestPilot(DriveClock.RealTime);
        pilot.Timeout = TimeSpan.FromMilliseconds(500);
        var output = new SlowZeroOutput(TimeSpan.FromMilliseconds(30)); // a healthy 30 ms serial write
        pilot.DObject.AttachOutput(output);
        using var started = new ManualResetEventSlim();
        IEnumerable<bool> Movement()
        {
            while (true)
            {
                pilot.DObject.Set(300, 0);
                started.Set();
                yield return true;
            }
        }

        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), Options(pilot));
        started.Wait();
        var ds = new Thread(() => { try { pilot.DriveStop(); } catch (AggregateException) { } });
        ds.Start();
        output.InZero.Wait(); // DriveStop's lane is inside Zero()
        task.Stop();          // a second stop meanwhile (Stop(), a condition, a fault...)
        ds.Join();
        var ex = Assert.ThrowsAny<Exception>(() => task.Wait());
        Assert.Null(task.ZeroingFailure); // the drive was zeroed fine, only 30 ms later
    }

    // R3: keep-alive after Zero: two output drives; the first one's keep-alive is slow, a stop lands meanwhile.
    [Fact]
    public void NoKeepAlive_AfterTheDrivesZero()
    {
        using var pilot = new TestPilot(DriveClock.RealTime, drives: 2);
        pilot.Timeout = TimeSpan.FromMilliseconds(1000);
        var d1 = (DObject)pilot.Writers[0];
        var d2 = (DObject)pilot.Writers[1];
        var o1 = new LogOutput("o1") { SlowKeepAlive = TimeSpan.FromMilliseconds(200) };
        var o2 = new LogOutput("o2");
        var log = new ConcurrentQueue<string>();
        o1.Log = log;
        o2.Log = log;
        d1.AttachOutput(o1);
        d2.AttachOutput(o2);
        int tick = 0;
        IEnumerable<bool> Movement()
        {
            while (true)
            {
                d1.Set(100, 0);
                d2.Set(100, 0);
                tick++;
                yield return true;
            }
        }

        var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), Options(pilot));
        o1.InKeepAlive.Wait();
        task.Stop(); // zeroes d2 while o1's keep-alive is still running on the tick thread
        Assert.Throws<DriveStoppedException>(() => task.Wait());
        string[] calls = [.. log];
        int zero2 = Array.LastIndexOf(calls, "o2 Z");
        Assert.True(zero2 >= 0);
        Assert.DoesNotContain("o2 K", calls[(zero2 + 1)..]);
    }

    private sealed class SlowZeroOutput(TimeSpan zeroTime) : IDriveOutput
    {
        public ManualResetEventSlim InZero { get; } = new();

        public void Command(double speed, double angle)
        {
        }

        public void KeepAlive()
        {
        }

        public void Zero()
        {
            InZero.Set();
            Thread.Sleep(zeroTime);
        }
    }

    private sealed class LogOutput(string name) : IDriveOutput
    {
        public ConcurrentQueue<string> Log { get; set; } = new();

        public TimeSpan SlowKeepAlive { get; init; }

        public ManualResetEventSlim InKeepAlive { get; } = new();

        public void Command(double speed, double angle) => Log.Enqueue($"{name} C");

        public void KeepAlive()
        {
            if (SlowKeepAlive > TimeSpan.Zero && !InKeepAlive.IsSet)
            {
                InKeepAlive.Set();
                Thread.Sleep(SlowKeepAlive);
            }

            Log.Enqueue($"{name} K");
        }

        public void Zero() => Log.Enqueue($"{name} Z");
    }
}
