using System.Globalization;
using ClumsyCore.Tests.Scheduling;

namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// The watchdog's own thread, on the real clock: it tunes itself for prompt wake-ups (SCHED_FIFO above
/// the loops where the process may, and a minimal timer slack in any case), so that a stalled task is
/// stopped on time even when the machine is busy. Read from the kernel, through /proc.
/// </summary>
[Collection(DefaultSpinGroup.Name)]
public sealed class WatchdogThreadTests
{
    private const int DefaultSlackNs = 50_000;

    [Fact]
    public void OnTheRealClock_TheWatchdogThread_TunesItself_ItDoesNotInheritItsCreatorsTimerSlack()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        // Thread names show in /proc as their first 15 bytes: a short, unique pilot name.
        string name = "w" + Guid.NewGuid().ToString("N")[..4];
        string comm = $"{name}.SecurityCheck"[..15];
        TestPilot? pilot = null;
        try
        {
            // The pilot starts its watchdog when its first drive is registered, on the thread that
            // builds it: one with the kernel's default slack, which the watchdog would otherwise keep.
            LinuxNativeTests.OnNewThread(() =>
            {
                Assert.Equal(0, LinuxNativeTests.SetTimerSlack(DefaultSlackNs));
                pilot = new TestPilot(DriveClock.RealTime, name: name);
                return true;
            });

            int tid = 0;
            Assert.True(SpinWait.SpinUntil(() => (tid = KernelView.ThreadNamed(comm)) != 0, TimeSpan.FromSeconds(10)), $"no thread '{comm}'");
            string text;
            try
            {
                text = File.ReadAllText($"/proc/{tid}/timerslack_ns");
            }
            catch (UnauthorizedAccessException)
            {
                return; // another thread's slack is readable only with CAP_SYS_NICE (as root, which CI is)
            }

            long slack = long.Parse(text.Trim(), CultureInfo.InvariantCulture);
            int policy = int.Parse(File.ReadAllText($"/proc/{tid}/stat").Split(')')[1].Split(' ', StringSplitOptions.RemoveEmptyEntries)[38], CultureInfo.InvariantCulture);

            // 1 ns where the thread runs SCHED_OTHER; a SCHED_FIFO thread keeps none (0, Linux 6.7 and later).
            Assert.True(slack <= 1, $"the watchdog thread's timer slack is {slack} ns (policy {policy})");
        }
        finally
        {
            pilot?.Dispose();
        }
    }

    [Fact]
    public void AWatchdogStartsItsThreadOnce_AndNeverAfterItWasStopped()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: "watchdog-start");

        var running = new PilotWatchdog(pilot);
        Assert.False(running.IsStarted);
        running.Start();
        running.Start();
        Assert.True(running.IsStarted);
        running.Stop(wait: true);

        // Stopped before it started (a pilot disposed before its first drive): a later Start must not
        // bring a watchdog thread back for a pilot that is gone.
        var stopped = new PilotWatchdog(pilot);
        stopped.Stop(wait: true);
        stopped.Start();
        Assert.False(stopped.IsStarted);
    }
}
