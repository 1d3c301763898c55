using ClumsyCore.Tests.Reliability;

namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// <see cref="IDriveOutput"/>, the last link to the motors: every accepted command and every zeroing
/// pushed synchronously in the tick, a keep-alive per control cycle, nothing after a stop.
/// </summary>
public sealed class DriveOutputTests
{
    private static readonly TimeSpan Limit = TimeSpan.FromSeconds(30);

    private static DriveTaskOptions Options(PilotBase pilot) => new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "output" };

    [Fact]
    public void EveryAcceptedCommand_IsPushedInTheTick_WithAKeepAlivePerCycle_AndTheEndLeavesTheLastCommand()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        var output = new RecordingOutput(vt.Clock);
        pilot.DObject.AttachOutput(output);
        IEnumerable<bool> Movement()
        {
            for (int i = 1; i <= 5; i++)
            {
                pilot.DObject.Set(100 * i, 0.01 * i);
                Assert.Equal($"C {100 * i} {0.01 * i}", output.Last); // synchronously, before Set returned
                yield return true;
            }
        }

        Assert.Equal(0, DriveTask.WaitDriveTask(pilot.Bind(Movement()), Options(pilot)));

        string[] calls = output.Calls;
        Assert.Equal("Z", calls[0]); // attaching pushes the drive's current state (zero)
        Assert.Equal(
            ["C 100 0.01", "K", "C 200 0.02", "K", "C 300 0.03", "K", "C 400 0.04", "K", "C 500 0.05", "K"],
            calls[1..]);

        // Every call came in the tick that made it: each command and its keep-alive at that tick's time.
        long[] at = output.Times;
        for (int i = 1; i < at.Length; i += 2)
        {
            Assert.Equal(at[i], at[i + 1]);
            Assert.Equal(VirtualTime.Ms(20 * ((i - 1) / 2)), at[i] - at[1]);
        }
    }

    [Fact]
    public void AStop_PushesZero_AndNothingOfTheStoppingTaskAfterIt_NorAnyKeepAlive()
    {
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock);
                var output = new RecordingOutput(vt.Clock);
                pilot.DObject.AttachOutput(output);
                DriveTask? task = null;
                IEnumerable<bool> Movement()
                {
                    for (int i = 0; ; i++)
                    {
                        if (i == 3)
                        {
                            pilot.DriveStop(); // the late-write race: this MoveNext goes on after the zero
                            Assert.False(pilot.DObject.Set(999, 0.5));
                            pilot.DObject.vCmd = 777;
                        }

                        pilot.DObject.Set(300, 0.1);
                        yield return true;
                    }
                }

                task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), Options(pilot));
                Assert.Throws<DriveStoppedException>(() => task.Wait());
                vt.Clock.Sleep(TimeSpan.FromSeconds(1)); // and nothing later either

                string[] calls = output.Calls;
                int zero = Array.LastIndexOf(calls, "Z");
                Assert.True(zero > 0, string.Join(", ", calls));
                Assert.Equal(calls.Length - 1, zero); // the zero is the last thing the motor heard
                Assert.Equal(3, calls.Count(c => c == "K"));
                Assert.DoesNotContain(calls, c => c.StartsWith("C 999", StringComparison.Ordinal) || c.StartsWith("C 777", StringComparison.Ordinal));
                Assert.Equal((0.0, 0.0), pilot.DObject.Read());
            },
            Limit,
            () => "stop pushes zero");
    }

    [Fact]
    public void KeepAliveFails_TheTaskFaults_AndTheDriveIsZeroed()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        var output = new RecordingOutput(vt.Clock) { FailKeepAliveAt = 2 };
        pilot.DObject.AttachOutput(output);
        IEnumerable<bool> Movement()
        {
            while (true)
            {
                pilot.DObject.Set(300, 0);
                yield return true;
            }
        }

        var ex = Assert.Throws<IOException>(() => DriveTask.WaitDriveTask(pilot.Bind(Movement()), Options(pilot)));

        Assert.Contains("keep-alive", ex.Message, StringComparison.Ordinal);
        Assert.Equal("Z", output.Last);
        Assert.Equal((0.0, 0.0), pilot.DObject.Read());
    }

    [Fact]
    public void CommandFails_TheMovementSeesIt_TheTaskFaults_AndTheDriveIsZeroed()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        var output = new RecordingOutput(vt.Clock) { FailCommandAbove = 1000 };
        pilot.DObject.AttachOutput(output);
        IEnumerable<bool> Movement()
        {
            for (int i = 0; ; i++)
            {
                pilot.DObject.Set(400 * i, 0);
                yield return true;
            }
        }

        var ex = Assert.Throws<IOException>(() => DriveTask.WaitDriveTask(pilot.Bind(Movement()), Options(pilot)));

        Assert.Contains("refused", ex.Message, StringComparison.Ordinal);
        Assert.Equal("Z", output.Last);
        Assert.True(pilot.AllDrivesZero());
    }

    [Fact]
    public void OutputWhoseZeroHangs_TheOtherDrivesAreStillZeroed_AndTheStopReturns()
    {
        using var gate = new ManualResetEventSlim(true); // open: the attach's own zero goes through
        HangGuard.Run(
            () =>
            {
                using var vt = new VirtualTime();
                using var pilot = new TestPilot(vt.Clock, drives: 2);
                pilot.Timeout = TimeSpan.FromMilliseconds(100);
                DObject first = pilot.DObject;
                DObject second = pilot.Writers.OfType<DObject>().Last();
                var hanging = new RecordingOutput(vt.Clock) { ZeroGate = gate };
                first.AttachOutput(hanging);
                IEnumerable<bool> Movement()
                {
                    while (true)
                    {
                        first.Set(300, 0);
                        second.Set(300, 0);
                        yield return true;
                    }
                }

                var task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Movement()), Options(pilot));
                vt.Clock.Sleep(TimeSpan.FromMilliseconds(60));
                gate.Reset();
                var failure = Assert.Throws<AggregateException>(pilot.DriveStop);

                Assert.Contains(failure.InnerExceptions, e => e is TimeoutException && e.Message.Contains("drive0", StringComparison.Ordinal));
                Assert.Equal((0.0, 0.0), second.Read());
                Assert.Equal((0.0, 0.0), first.Read()); // the memory zero came before the hung push
                var stop = Assert.Throws<DriveStoppedException>(() => task.Wait());
                Assert.NotNull(stop.ZeroingFailure);
                gate.Set();
            },
            Limit,
            () => "hanging output");
        gate.Set();
    }

    [Fact]
    public void AttachOutput_Validates_AndPushesTheCurrentCommand()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        Assert.Throws<ArgumentNullException>(() => pilot.DObject.AttachOutput(null!));
        pilot.DObject.Set(120, 0.2);
        var output = new RecordingOutput(vt.Clock);
        pilot.DObject.AttachOutput(output);
        Assert.Equal(["C 120 0.2"], output.Calls);
        Assert.Same(output, pilot.DObject.Output);
        var again = Assert.Throws<InvalidOperationException>(() => pilot.DObject.AttachOutput(new RecordingOutput(vt.Clock)));
        Assert.Contains("already has an output", again.Message, StringComparison.Ordinal);
    }

    [Fact]
    public void AttachOutput_WhoseFirstPushFails_IsNotAttached_AndCanBeRetried()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        pilot.DObject.Set(2000, 0);
        Assert.Throws<IOException>(() => pilot.DObject.AttachOutput(new RecordingOutput(vt.Clock) { FailCommandAbove = 1000 }));
        Assert.Null(pilot.DObject.Output);
        var working = new RecordingOutput(vt.Clock);
        pilot.DObject.AttachOutput(working);
        Assert.Equal(["C 2000 0"], working.Calls);
    }

    /// <summary>Records every call with its time; can fail or hang on demand.</summary>
    private sealed class RecordingOutput(DriveClock clock) : IDriveOutput
    {
        private readonly Lock _lock = new();
        private readonly List<(string Call, long At)> _calls = [];
        private int _keepAlives;

        public int FailKeepAliveAt { get; init; } = int.MaxValue;

        public double FailCommandAbove { get; init; } = double.MaxValue;

        public ManualResetEventSlim? ZeroGate { get; init; }

        public string[] Calls
        {
            get
            {
                lock (_lock)
                {
                    return [.. _calls.Select(c => c.Call)];
                }
            }
        }

        public long[] Times
        {
            get
            {
                lock (_lock)
                {
                    return [.. _calls.Select(c => c.At)];
                }
            }
        }

        public string? Last => Calls.LastOrDefault();

        public void Command(double speed, double angle)
        {
            if (speed > FailCommandAbove)
            {
                throw new IOException($"the controller refused {speed} mm/s");
            }

            Add(FormattableString.Invariant($"C {speed} {angle}"));
        }

        public void Zero()
        {
            ZeroGate?.Wait();
            Add("Z");
        }

        public void KeepAlive()
        {
            if (++_keepAlives == FailKeepAliveAt)
            {
                throw new IOException("the controller's keep-alive write timed out");
            }

            Add("K");
        }

        private void Add(string call)
        {
            lock (_lock)
            {
                _calls.Add((call, clock.Timestamp));
            }
        }
    }
}
