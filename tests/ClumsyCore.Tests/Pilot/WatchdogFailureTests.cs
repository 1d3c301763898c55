using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// The watchdog when the writers misbehave, in virtual time: a writer that cannot be zeroed is
/// tried again one timeout after each attempt (not at once, which would spin the watchdog), each
/// attempt counted and logged; a writer that cannot say whether it is zero counts as moving; a check
/// that throws is logged and the watchdog keeps watching.
/// </summary>
public sealed class WatchdogFailureTests
{
    private static string[] Messages(ListLogger log, LogLevel level)
    {
        lock (log.Entries)
        {
            return [.. log.Entries.Where(e => e.Level == level).Select(e => e.Message)];
        }
    }

    [Fact]
    public void AWriterThatCannotBeZeroed_IsTriedAgainOneTimeoutAfterEachAttempt_EachCountedAndLogged()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        using var pilot = new TestPilot(vt.Clock, logger: log) { Timeout = TimeSpan.FromMilliseconds(100) };
        var lift = new CustomWriter(vt.Clock, "lift", failOnZero: true);
        pilot.RegisterWriter(lift);
        lift.Write(5);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(350)); // attempts at 100, 200 and 300 ms

        Assert.Equal(3, pilot.WatchdogStops);
        Assert.Equal(3, lift.ZeroCalls);
        Assert.Equal(
            [
                "Pilot 'test-pilot': SecurityCheck watchdog stopped the vehicle: drive 'lift' has held a non-zero command for 100 ms with no DriveTask running, DriveTaskTimeout is 100 ms.",
                "Pilot 'test-pilot': SecurityCheck watchdog stopped the vehicle: drive 'lift' has held a non-zero command for 200 ms with no DriveTask running, DriveTaskTimeout is 100 ms.",
                "Pilot 'test-pilot': SecurityCheck watchdog stopped the vehicle: drive 'lift' has held a non-zero command for 300 ms with no DriveTask running, DriveTaskTimeout is 100 ms.",
            ],
            Messages(log, LogLevel.Warning));
        Assert.Equal(Enumerable.Repeat("Pilot 'test-pilot': zeroing the drives failed.", 3), Messages(log, LogLevel.Critical));
        Assert.Equal(5, lift.Value);
    }

    [Fact]
    public void AWriterWhoseIsZeroThrows_CountsAsMoving_AndIsZeroedByTheWatchdog()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock) { Timeout = TimeSpan.FromMilliseconds(100) };
        var odd = new OddWriter(isZeroThrows: true, lastWriteThrows: false);
        pilot.RegisterWriter(odd);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(150));

        Assert.Equal(1, pilot.WatchdogStops); // at 100 ms: "held" since its last write at 0
        Assert.Equal(1, odd.ZeroCalls);
    }

    [Fact]
    public void ACheckThatThrows_IsLogged_AndTheWatchdogKeepsWatching()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        using var pilot = new TestPilot(vt.Clock, logger: log) { Timeout = TimeSpan.FromMilliseconds(100) };
        pilot.RegisterWriter(new OddWriter(isZeroThrows: false, lastWriteThrows: true)); // a custom writer: looked at once a timeout

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(250)); // checks at 100 and 200 ms, each failing on that writer
        Assert.Equal(Enumerable.Repeat("Pilot 'test-pilot': the watchdog's check failed; it keeps watching.", 2), Messages(log, LogLevel.Error));
        Assert.Equal(0, pilot.WatchdogStops);

        pilot.DObject.Set(300, 0); // the first writer: rule (b) finds it before it reaches the odd one
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(150));

        Assert.Equal(1, pilot.WatchdogStops);
        Assert.Equal((0.0, 0.0), pilot.DObject.Read());
    }

    /// <summary>A custom writer whose IsZero or LastWriteTimestamp throws (a driver with a broken status read).</summary>
    private sealed class OddWriter(bool isZeroThrows, bool lastWriteThrows) : IDriveWriter
    {
        private int _zeroCalls;

        public string Name => "odd";

        public bool IsZero => isZeroThrows ? throw new IOException("status read failed") : true;

        public long LastWriteTimestamp => lastWriteThrows ? throw new IOException("timestamp read failed") : 0;

        public int ZeroCalls => Volatile.Read(ref _zeroCalls);

        public void Zero() => Interlocked.Increment(ref _zeroCalls);
    }
}
