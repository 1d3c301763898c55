namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// What <see cref="ThreadTuning"/> asks the operating system for and says it got, on a thread of its own; the expected
/// answer is probed on another fresh thread, since it depends on what the process may do (CAP_SYS_NICE, RLIMIT_NICE).
/// SCHED_FIFO for loops (<see cref="DriveThreadPriority.RealTime"/>) is left to DefaultSpinTests, which own its count.
/// </summary>
public sealed class ThreadTuningTests
{
    [Fact]
    public void Apply_Raised_GetsANiceValueWhereTheProcessMayRaiseOne_AndSaysWhetherItDid()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-10));

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.Raised), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused, granted);
        Assert.Equal(1, slack); // and the thread's sleeps are not deferred by the default 50 µs of slack
    }

    [Fact]
    public void Apply_Normal_LeavesThePriority_ButSetsTheTimerSlack()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        int fifoLoops = ThreadTuning.FifoLoops;

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.Apply(DriveThreadPriority.Normal), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(GrantedPriority.Normal, granted);
        Assert.Equal(1, slack);
        ThreadTuning.Release(granted);
        Assert.Equal(fifoLoops, ThreadTuning.FifoLoops);
    }

    [Fact]
    public void ApplyWatchdog_GetsSchedFifoOrElseANiceValueWhereTheProcessMay_AndSaysWhichItGot()
    {
        if (!LinuxNative.IsSupported)
        {
            return;
        }

        bool mayFifo = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadFifo(ThreadTuning.WatchdogFifoPriority));
        bool mayRaise = LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadNice(-15));
        GrantedPriority expected = mayFifo ? GrantedPriority.RealTime : mayRaise ? GrantedPriority.Raised : GrantedPriority.Refused;

        (GrantedPriority granted, int slack) = LinuxNativeTests.OnNewThread(() => (ThreadTuning.ApplyWatchdog(), LinuxNativeTests.GetTimerSlack()));

        Assert.Equal(expected, granted);

        // 1 ns asked; a kernel that keeps no timer slack for real-time threads (Linux 6.7 and later) reports 0 for a SCHED_FIFO one.
        Assert.True(slack == 1 || (granted == GrantedPriority.RealTime && slack == 0), $"timer slack {slack} ns with {granted}");
    }
}
