using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// Which thread zeroes what, and what a write that lands in the middle of a stop does: a custom
/// writer is zeroed on a background lane of its own (named for the pilot and the writer), and on the
/// calling thread once the pilot is disposed; the watchdog zeroes on its own thread; a write of the
/// stopping task that arrives while the drives are being zeroed is refused, so the drive stays at 0.
/// </summary>
public sealed class ZeroingThreadTests
{
    private static DriveTaskOptions Options(PilotBase pilot) => new() { Clock = pilot.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = "run" };

    [Fact]
    public void ACustomWriter_IsZeroedOnABackgroundLaneOfItsOwn_AndOnTheCallerOnceThePilotIsDisposed()
    {
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock);
        var lift = new ThreadRecordingWriter("lift");
        pilot.RegisterWriter(lift);

        pilot.DriveStop();
        (string? name, bool background, int id) = Assert.Single(lift.Zeroed);
        Assert.Equal("test-pilot.zero.lift", name);
        Assert.True(background); // a lane hung in a driver must not keep the process alive
        Assert.NotEqual(Environment.CurrentManagedThreadId, id);

        pilot.Dispose(); // zeroes once more on its lane, then ends the lanes
        Assert.Equal(2, lift.Zeroed.Count);

        pilot.DriveStop(); // no lane any more: zeroed here, as a last resort
        Assert.Equal(3, lift.Zeroed.Count);
        Assert.Equal(Environment.CurrentManagedThreadId, lift.Zeroed[2].Id);
    }

    [Fact]
    public void TheWatchdog_ZeroesOnItsOwnThread()
    {
        using var vt = new VirtualTime();
        using var pilot = new ThreadRecordingPilot(vt.Clock) { Timeout = TimeSpan.FromMilliseconds(100) };
        DObject drive = pilot.AddDrive();
        drive.Set(200, 0);
        int before = pilot.Changes.Count;

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(150));

        Assert.Equal(1, pilot.WatchdogStops);
        Assert.Equal((0.0, 0.0), drive.Read());
        Assert.Equal(["rec.SecurityCheck"], pilot.Changes.Skip(before).Select(c => c.Name));
        Assert.NotEqual(Environment.CurrentManagedThreadId, pilot.Changes[^1].Id);
    }

    [Fact]
    public void AWriteOfTheStoppingTask_LandingWhileTheDrivesAreZeroed_IsRefused_AndTheDriveStaysAtZero()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock) { Timeout = TimeSpan.FromSeconds(5) };
        DObject drive = pilot.DObject;
        var intruder = new IntruderWriter(drive); // writes the drive from its lane once the drive reads 0
        pilot.RegisterWriter(intruder);
        IEnumerable<bool> Drive()
        {
            for (int i = 0; i < 500; i++)
            {
                drive.Set(300, 0.1);
                yield return true;
            }
        }

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive()), Options(pilot));
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(60));
        long refused = pilot.RefusedWrites;

        pilot.DriveStop();
        Assert.Throws<DriveStoppedException>(() => task.Wait());

        Assert.False(intruder.Accepted); // the gate was closed before the zeroing began
        Assert.Equal(refused + 1, pilot.RefusedWrites);
        Assert.Equal((0.0, 0.0), drive.Read());
    }

    [Fact]
    public void ASecondStop_WhileALaneIsStillZeroingForTheFirst_WaitsForIt_AndZeroesAgain()
    {
        using var entered = new ManualResetEventSlim(false);
        using var release = new ManualResetEventSlim(false);
        using var vt = new VirtualTime();
        using var pilot = new ThreadRecordingPilot(vt.Clock) { Timeout = TimeSpan.FromSeconds(10) };
        pilot.AddDrive();
        var lift = new GatedWriter(entered, release);
        pilot.RegisterWriter(lift);
        long zeroings = pilot.Zeroings;
        var errors = new Exception?[2];
        Thread Stop(int i)
        {
            var t = new Thread(() =>
            {
                try
                {
                    pilot.DriveStop();
                }
                catch (Exception ex)
                {
                    errors[i] = ex;
                }
            })
            { IsBackground = true };
            t.Start();
            return t;
        }

        Thread first = Stop(0);
        Assert.True(entered.Wait(TimeSpan.FromSeconds(20)), "the first stop never reached the lift");
        Thread second = Stop(1);

        // The second stop finds the lift's lane busy, zeroes the drive here, then waits for the lane.
        Assert.True(SpinWait.SpinUntil(() => pilot.Changes.Any(c => c.Id == second.ManagedThreadId), TimeSpan.FromSeconds(20)));
        release.Set();
        Assert.True(first.Join(TimeSpan.FromSeconds(20)));
        Assert.True(second.Join(TimeSpan.FromSeconds(20)));

        Assert.Equal([null, null], errors);
        Assert.Equal(2, lift.ZeroCalls); // the second stop asked the lane again once it was free
        Assert.Equal(zeroings + 2, pilot.Zeroings);
    }

    /// <summary>A custom writer whose first Zero() blocks until released; later ones return at once.</summary>
    private sealed class GatedWriter(ManualResetEventSlim entered, ManualResetEventSlim release) : IDriveWriter
    {
        private int _zeroCalls;

        public string Name => "gated-lift";

        public bool IsZero => true;

        public long LastWriteTimestamp => 0;

        public int ZeroCalls => Volatile.Read(ref _zeroCalls);

        public void Zero()
        {
            if (Interlocked.Increment(ref _zeroCalls) == 1)
            {
                entered.Set();
                release.Wait(TimeSpan.FromSeconds(20));
            }
        }
    }

    /// <summary>A custom writer recording the thread of every Zero().</summary>
    private sealed class ThreadRecordingWriter(string name) : IDriveWriter
    {
        private readonly Lock _lock = new();
        private readonly List<(string? Name, bool Background, int Id)> _zeroed = [];

        public string Name => name;

        public bool IsZero => true;

        public long LastWriteTimestamp => 0;

        public List<(string? Name, bool Background, int Id)> Zeroed
        {
            get
            {
                lock (_lock)
                {
                    return [.. _zeroed];
                }
            }
        }

        public void Zero()
        {
            lock (_lock)
            {
                _zeroed.Add((Thread.CurrentThread.Name, Thread.CurrentThread.IsBackground, Environment.CurrentManagedThreadId));
            }
        }
    }

    /// <summary>
    /// A custom writer whose first Zero() (on its lane) waits until <paramref name="target"/> has been
    /// zeroed on the stopping thread and then writes it: a movement's write arriving mid-stop, made deterministic.
    /// </summary>
    private sealed class IntruderWriter(DObject target) : IDriveWriter
    {
        private int _calls;

        public bool? Accepted { get; private set; }

        public string Name => "intruder";

        public bool IsZero => true;

        public long LastWriteTimestamp => 0;

        public void Zero()
        {
            if (Interlocked.Increment(ref _calls) != 1)
            {
                return;
            }

            Assert.True(SpinWait.SpinUntil(() => target.IsZero, TimeSpan.FromSeconds(4)), "the drive was never zeroed");
            Accepted = target.Set(500, 0);
        }
    }

    /// <summary>A pilot recording the thread of every BeforeCommandChange (every write and zeroing of its drives).</summary>
    private sealed class ThreadRecordingPilot(DriveClock clock, ILogger? logger = null) : PilotBase("rec", clock, logger)
    {
        private readonly Lock _lock = new();
        private readonly List<(string? Name, int Id)> _changes = [];

        public List<(string? Name, int Id)> Changes
        {
            get
            {
                lock (_lock)
                {
                    return [.. _changes];
                }
            }
        }

        public override Pose ReadPose() => new(0, 0, 0, Clock.Timestamp);

        public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, true);

        protected internal override void BeforeCommandChange()
        {
            lock (_lock)
            {
                _changes.Add((Thread.CurrentThread.Name, Environment.CurrentManagedThreadId));
            }
        }
    }
}
